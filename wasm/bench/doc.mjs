// doc.mjs - replaces a generated block of a Markdown file: the lines between
// `<!-- NAME:begin -->` and `<!-- NAME:end -->` (wasm/bench/run.sh writes
// docs/WASM.md's figures this way, so that they are never typed by hand).
//
//   node wasm/bench/doc.mjs FILE NAME < block.md
import { readFileSync, writeFileSync } from 'node:fs';
import { pathToFileURL } from 'node:url';

// The block NAME of `text`, or null when the markers are missing.
export function block(text, name) {
  const m = text.match(new RegExp(`<!-- ${name}:begin -->\\n([\\s\\S]*?)<!-- ${name}:end -->`));
  return m ? m[1] : null;
}

// `text` with block NAME replaced by `body` (a string ending in a newline).
export function splice(text, name, body) {
  if (block(text, name) === null) throw new Error(`no <!-- ${name}:begin --> ... <!-- ${name}:end --> block`);
  return text.replace(new RegExp(`(<!-- ${name}:begin -->\\n)[\\s\\S]*?(<!-- ${name}:end -->)`), (_, a, b) => a + body + b);
}

export function spliceFile(file, name, body) {
  writeFileSync(file, splice(readFileSync(file, 'utf8'), name, body));
}

if (import.meta.url === pathToFileURL(process.argv[1] || '').href) {
  const [file, name] = process.argv.slice(2);
  if (!file || !name) {
    console.error('usage: node wasm/bench/doc.mjs FILE NAME < block.md');
    process.exit(2);
  }
  spliceFile(file, name, readFileSync(0, 'utf8'));
}
