// worker.mjs: the module worker of js/README.md ("Web Workers"), served
// beside worker.html. Workers do not see the page's import map, so the
// package is imported by its path; the decoder is created before the first
// message can arrive, and awaited inside the handler, so none is lost.
import { createDecoder } from './dist/index.mjs';
const ready = createDecoder();
onmessage = async ({ data: url }) => {
  const decoder = await ready;
  for await (const e of decoder.stream(await fetch(url))) {
    if (e.type === 'header') postMessage({ indices: e.animation.indices }, [e.animation.indices.buffer]);
    if (e.type === 'segment') {
      const { frameCount, mean, basis, features, positions } = e.segment;
      const arrays = positions ? { positions } : { mean, basis, features }; // FAMC: its positions
      postMessage({ index: e.index, frameCount, ...arrays }, Object.values(arrays).map((a) => a.buffer));
      e.animation.releaseSegment(e.index);
    }
  }
  postMessage({ done: true });
};
