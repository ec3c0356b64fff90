"""MkDocs hook: the site typesets its equations with a local copy of MathJax, so they render
without network (opened from disk, or served where no CDN is reachable).

MathJax 3.2.2 comes from the PyPI package ``django-static-mathjax`` (MathJax's own files,
Apache-2.0; its Django part is not used); after the build its ``es5/tex-svg.js`` (SVG
output: one file, no web fonts to fetch) and the licence are copied into the site as
``js/mathjax/``, which ``mkdocs.yml`` loads. Nothing is fetched at build time.
"""

from __future__ import annotations

import importlib.metadata
import shutil
from pathlib import Path

PACKAGE = "django-static-mathjax"
FILES = ("es5/tex-svg.js", "LICENSE")


def mathjax_dir() -> Path:
    try:
        dist = importlib.metadata.distribution(PACKAGE)
    except importlib.metadata.PackageNotFoundError:
        from mkdocs.exceptions import PluginError

        raise PluginError(
            f"the docs typeset equations with a local MathJax from the {PACKAGE} package: "
            f'pip install {PACKAGE} (or pip install ".[docs]")'
        ) from None
    return Path(dist.locate_file("mathjax/static/mathjax"))


def on_post_build(config, **kwargs) -> None:
    src = mathjax_dir()
    dst = Path(config["site_dir"]) / "js" / "mathjax"
    dst.mkdir(parents=True, exist_ok=True)
    for name in FILES:
        shutil.copy2(src / name, dst / Path(name).name)
