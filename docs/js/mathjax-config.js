// MathJax 3 configuration for pymdownx.arithmatex (generic mode): math is typeset in the
// reader's browser by the site's own copy of MathJax (js/mathjax/tex-svg.js, copied in by
// docs/mathjax_hook.py), so it needs no network; the site build itself fetches nothing.
window.MathJax = {
  tex: {
    inlineMath: [["\\(", "\\)"]],
    displayMath: [["\\[", "\\]"]],
    processEscapes: true,
    processEnvironments: true,
    macros: { argmax: "\\operatorname*{arg\\,max}" }
  },
  options: {
    ignoreHtmlClass: ".*|",
    processHtmlClass: "arithmatex"
  }
};

// Material's instant navigation: typeset again after each page change.
if (typeof document$ !== "undefined") {
  document$.subscribe(() => {
    if (window.MathJax && MathJax.typesetPromise) {
      MathJax.startup.output.clearCache();
      MathJax.typesetClear();
      MathJax.texReset();
      MathJax.typesetPromise();
    }
  });
}
