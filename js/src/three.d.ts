// Types of dmc-decoder/three (dist/three.mjs). three is a peer dependency;
// its types come from @types/three.
import { AnimationClip, Box3, Loader, LoadingManager, Material, Mesh, BufferGeometry, Texture } from 'three';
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
  };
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
