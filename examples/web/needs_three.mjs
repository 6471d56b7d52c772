// needs_three.mjs: loads a page's module that imports three.js, and says
// what is missing when three.js is not installed (make web-npm) instead of
// leaving the page blank. The page's #info element shows it.
export function start(url) {
  return import(url).catch((e) => {
    const info = document.getElementById('info');
    info.className = 'error';
    info.textContent = 'This page needs three.js, which is not installed here (' + e.message + ').\n' +
      'Run `make web-npm` (make demo runs it when npm can reach its registry), then reload.';
  });
}
