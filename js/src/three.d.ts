// Types of dmc-decoder/three (dist/three.mjs). three is a peer dependency;
// its types come from @types/three.
import { AnimationClip, Box3, Loader, LoadingManager, Material, Mesh, BufferGeometry, Object3D, Texture } from 'three';
import type { Animation, Bytes, DecodeEvent, Decoder, Segment, Source } from './index.mjs';

export declare const TEX_WIDTH: 2048;
/** The GLSL a patched vertex shader starts with: dmcReconstruct(int v), dmcNormal(int v, vec3 p). */
export declare const DMC_GLSL: string;

export interface DMCMeshOptions {
  /** Free the decoder's copy of each segment once it is on the GPU (default true; positionsAt then refuses its frames). */
  releaseSegments?: boolean;
  /** Draw the vertex map's vertices with their UVs when the file has them (files made from glTF; default true). */
  useVertexMap?: boolean;
}

export interface DMCMeshEventMap {
  header: { animation: Animation };
  segment: { index: number; segment: Segment; animation: Animation };
  complete: { animation: Animation };
  error: { error: unknown };
}

/** A dmc animation as a mesh: its material's vertex shader reconstructs the
 * positions and the frame's vertex normals on the GPU. */
export declare class DMCMesh<TMaterial extends Material | Material[] = Material>
  extends Mesh<BufferGeometry, TMaterial> {
  constructor(material?: TMaterial, options?: DMCMeshOptions);
  readonly isDMCMesh: true;
  /** the decoder's Animation, after the header event */
  readonly animation: Animation | null;
  /** the frame on screen */
  readonly frame: number;
  readonly complete: boolean;
  readonly fps: number;
  readonly duration: number;
  readonly frameCount: number;
  readonly framesDecoded: number;
  releaseSegments: boolean;
  useVertexMap: boolean;
  /** Seconds into the animation; shows frame floor(time * fps), held at the last decoded frame. */
  time: number;
  /** After the header: one clip, 'dmc', animating `.time` from 0 to duration (for an AnimationMixer). */
  animations: AnimationClip[];
  /** settles when the file is complete (meshes from DMCLoader) */
  loaded?: Promise<this>;
  /** Shows a frame (clamped to those decoded); returns it, or -1 before the first segment. */
  setFrame(frame: number): number;
  /** The CPU's positions of a frame (decoder order), also for a released segment (from its arrays, the same bits). */
  positionsAt(frame: number, out?: Float32Array): Float32Array;
  /** Makes a material draw this animation (`#include <begin_vertex>` / `<beginnormal_vertex>` replaced). */
  patchMaterial<M extends Material>(material: M): M;
  /** Feeds one decoder event. */
  handle(event: DecodeEvent | { type: string; segment?: Segment; animation?: Animation }): void;
  readonly dmcUniforms: {
    dmcFeatures: { value: Texture | null };
    dmcBasis: { value: Texture | null };
    dmcAdjacency: { value: Texture | null };
    dmcTexels: { value: number };
    dmcRow: { value: number };
    dmcDirect: { value: number };
  };
  /** the #defines of this mesh's shader variant ('#define DMC_MAPPED' with a vertex map) */
  dmcDefines(): string;
  addEventListener<K extends keyof DMCMeshEventMap>(type: K, listener: (event: DMCMeshEventMap[K] & { type: K; target: DMCMesh }) => void): void;
  addEventListener(type: string, listener: (event: any) => void): void;
  /** Frees its textures, geometry and depth materials (not its material). */
  dispose(): void;
}

/** Loads bare .dmc files. onLoad gets the mesh once its first frame can be drawn
 * (setStreaming(false): once complete); the mesh keeps streaming. */
export declare class DMCLoader extends Loader<DMCMesh> {
  constructor(manager?: LoadingManager);
  setDecoder(decoder: Decoder | Promise<Decoder>): this;
  /** cloned for each mesh; default a MeshStandardMaterial */
  setMaterial(material: Material): this;
  setStreaming(streaming: boolean): this;
  setMeshOptions(options: DMCMeshOptions): this;
  load(url: string, onLoad?: (mesh: DMCMesh) => void, onProgress?: (event: ProgressEvent) => void,
       onError?: (error: unknown) => void): void;
  loadAsync(url: string, onProgress?: (event: ProgressEvent) => void): Promise<DMCMesh>;
  parse(data: Bytes, onLoad?: (mesh: DMCMesh) => void, onError?: (error: unknown) => void): Promise<DMCMesh>;
  stream(source: Source | Promise<Source>): Promise<DMCMesh>;
}

/** The two textures of a PCA segment (modes 0 and 1; a FAMC segment has positions instead). */
export declare function packSegment(segment: Segment, vertexCount: number): {
  T: number; features: Float32Array; featureHeight: number; basis: Float32Array; basisWidth: number; frames: number;
};
export declare function packAdjacency(indices: Uint32Array, vertexCount: number): { data: Float32Array; height: number };

// ---- glTF with DMC_vertex_animation (docs/GLTF_EXTENSION.md) ----

export declare const DMC_EXTENSION: 'DMC_vertex_animation';

/** A stream target of the extension's JSON. */
export interface DMCStreamTargetDef {
  node: number;
  mesh: number;
  primitive: number;
  firstVertex: number;
  vertexCount: number;
  mirrored?: boolean;
}

/** A stream of the extension's JSON. */
export interface DMCStreamDef {
  name: string;
  bufferView: number;
  animation?: number;
  startTime: number;
  endTime: number;
  fps: number;
  frameCount: number;
  vertexCount: number;
  targets: DMCStreamTargetDef[];
}

/** A target as the plugin resolved it. */
export interface DMCStreamTarget {
  node: number;
  mesh: number;
  primitive: number;
  firstVertex: number;
  vertexCount: number;
  mirrored: boolean;
  /** GLTFLoader's Mesh or SkinnedMesh of (node, primitive); null if it is not in gltf.scene */
  object: Mesh | null;
  /** the plain Mesh drawn while the stream plays (made on first play): decoded world-space positions, per-frame normals.
   * GPU path: the vertex shader reconstructs them (a dmcSource attribute, a patched clone of the glTF's material);
   * CPU path (option `cpu`): position and normal attributes written each frame, the glTF's material itself. */
  streamMesh: Mesh | null;
}

/** Frame and blend weight of glTF time t: t clamped to [startTime, endTime], frame floor((t - startTime) * fps)
 * blended linearly with the next (weight 0 at a frame's time; the last frame at endTime). */
export declare function dmcFrameAt(stream: Pick<DMCStreamDef, 'startTime' | 'endTime' | 'fps' | 'frameCount'>, t: number):
  { frame: number; weight: number };

/** One stream of the extension: an Object3D (identity transform) at the root of gltf.scene. */
export declare class DMCStream extends Object3D {
  readonly isDMCStream: true;
  readonly stream: DMCStreamDef;
  /** the decoded stream (segments kept) */
  readonly animation: Animation;
  readonly targets: DMCStreamTarget[];
  /** positions and normals written on the CPU each frame (option `cpu`) instead of reconstructed in the vertex shader */
  readonly cpu: boolean;
  /** the uniforms every stream mesh's material shares (GPU path; slot 2 is the blend's second frame) */
  readonly dmcUniforms: Record<string, { value: any }>;
  /** the clip of gltf.animations that drives `time` (track `<uuid>.time`) */
  clip: AnimationClip | null;
  /** the frame shown (the lower one of a blend), -1 when not playing */
  readonly frame: number;
  /** the blend towards frame + 1, in [0, 1) */
  readonly weight: number;
  readonly fps: number;
  readonly frameCount: number;
  readonly startTime: number;
  readonly endTime: number;
  readonly playing: boolean;
  /** glTF seconds: a number shows the stream at that time; NaN (the value an AnimationMixer restores on stop) stops it */
  time: number;
  /** Shows the glTF's objects again. */
  stop(): void;
  /** The CPU's positions at glTF time t (vertexCount * 3 floats, glTF order, target k from firstVertex):
   * the decoded frame bit for bit at a frame's time, else the blend. */
  positionsAt(time: number, out?: Float32Array): Float32Array;
  /** Makes a material draw this stream (its vertex shader as the stream meshes'); needs a dmcSource attribute. */
  patchMaterial<M extends Material>(material: M): M;
  /** the #defines of the stream's shader variant */
  dmcDefines(): string;
  /** Frees the decoded stream, the stream meshes' geometries, their materials (the GPU path's clones) and textures. */
  dispose(): void;
}

export interface DMCGLTFPluginOptions {
  /** the decoder (default: createDecoder(), made once per registerDMC or per plugin options object) */
  decoder?: Decoder | Promise<Decoder>;
  /** draw the streams on the CPU (position and normal attributes written each frame, the glTF's materials
   * themselves) instead of in the vertex shader (default false) */
  cpu?: boolean;
}

/** The part of three's GLTFParser the plugin uses. */
export interface DMCGLTFParserLike {
  json: any;
  associations: Map<Object3D | Material | Texture, { nodes?: number; meshes?: number; primitives?: number } | undefined>;
  getDependency(type: 'bufferView', index: number): Promise<ArrayBuffer>;
  getDependency(type: string, index: number): Promise<any>;
}

/** What afterRoot takes and fills: GLTFLoader's result. */
export interface DMCGLTFLike {
  scene: Object3D;
  animations: AnimationClip[];
  userData: Record<string, any> & { dmcStreams?: DMCStream[] };
}

/** A GLTFLoader plugin: loader.register((parser) => new DMCGLTFPlugin(parser, { decoder })). */
export declare class DMCGLTFPlugin {
  constructor(parser: DMCGLTFParserLike, options?: DMCGLTFPluginOptions);
  readonly name: 'DMC_vertex_animation';
  readonly parser: DMCGLTFParserLike;
  options: DMCGLTFPluginOptions;
  /** Decodes the streams and adds a DMCStream per stream to gltf.scene and gltf.userData.dmcStreams, its clip to gltf.animations. */
  afterRoot(gltf: DMCGLTFLike): Promise<void>;
}

/** Registers DMCGLTFPlugin on a GLTFLoader (one decoder for all its loads); returns the loader. */
export declare function registerDMC<L extends { register(callback: (parser: any) => any): L }>(loader: L, options?: DMCGLTFPluginOptions): L;
