"""HTML pieces the sections share: the page's style and self-check, an embedded image, a table,
the formatting of numbers and the names the report gives splits and starts."""

from __future__ import annotations

import base64
import html
from pathlib import Path

import numpy as np
import pandas as pd

from ..io import read_json

STYLE = """
body{font-family:system-ui,-apple-system,Segoe UI,Roboto,sans-serif;max-width:1150px;margin:2em auto;padding:0 1em;color:#222}
h1{border-bottom:3px solid #2a7;padding-bottom:.3em} h2{margin-top:2em;border-bottom:1px solid #ccc}
table{border-collapse:collapse;margin:1em 0;font-size:.92em} th,td{border:1px solid #ccc;padding:.3em .6em;text-align:right}
.card{display:flex;gap:1.5em;align-items:flex-start} .card img{width:320px}
th{background:#f3f3f3} td:first-child,th:first-child{text-align:left}
img{max-width:100%;margin:.5em 0} .summary{background:#f6fbf8;border-left:4px solid #2a7;padding:.6em 1.2em}
.note{color:#555;font-size:.9em}
"""


# The page checks its own figures once loaded: a broken image is logged as a console error
# and counted on <body>, so a browser test can tell a report that renders from one that does not.
SELF_CHECK = """<script>
window.addEventListener("load", function () {
  var images = document.images, broken = 0;
  for (var i = 0; i < images.length; i++) {
    if (!images[i].complete || images[i].naturalWidth === 0) {
      broken++;
      console.error("image does not decode: " + images[i].alt);
    }
  }
  document.body.setAttribute("data-images", images.length);
  document.body.setAttribute("data-broken-images", broken);
});
</script>"""


def _img(png: bytes, alt: str) -> str:
    return f'<img alt="{html.escape(alt)}" src="data:image/png;base64,{base64.b64encode(png).decode()}">'


def _table(frame: pd.DataFrame, floatfmt: str = "{:.3f}") -> str:
    def cell(v):
        if isinstance(v, (float, np.floating)):
            if np.isnan(v):
                return "–"
            # counts that pandas turned into floats (a NaN in the column) print as integers
            return f"{int(v):,}" if float(v).is_integer() and abs(v) >= 1000 else floatfmt.format(v)
        if isinstance(v, (int, np.integer)) and abs(v) >= 1000:
            return f"{int(v):,}"
        return html.escape(str(v))

    head = "".join(f"<th>{html.escape(str(c))}</th>" for c in frame.columns)
    rows = "".join(
        "<tr>" + "".join(f"<td>{cell(v)}</td>" for v in row) + "</tr>" for row in frame.itertuples(index=False)
    )
    return f"<table><thead><tr>{head}</tr></thead><tbody>{rows}</tbody></table>"


def _as_list(value) -> list[str]:
    return [value] if isinstance(value, str) else list(value)


def _named(files, model: str, suffix: str) -> str:
    """The file of ``files`` named ``model + suffix``."""
    for f in files:
        if Path(f).as_posix().endswith(model + suffix):
            return f
    raise KeyError(f"no {model}{suffix} among the inputs")


def _figure_img(item: dict) -> str:
    """One figure of a JSON of titled PNGs (:func:`traversability.plots.write_figures`) as an
    image, its title the alt text."""
    return f'<img alt="{html.escape(item["title"])}" src="data:image/png;base64,{item["png"]}">'


def figures_section(path, heading: str, intro: str) -> list[str]:
    out = [f"<h2>{html.escape(heading)}</h2>", f"<p>{intro}</p>"]
    for item in read_json(path):
        out.append(f"<h3>{html.escape(item['title'])}</h3>")
        out.append(_figure_img(item))
    return out


# how the report names the dataset's splits
SPLIT_NAMES = {"val": "validation", "test": "real test", "evaluation": "synthetic evaluation"}


def _percent(value) -> str:
    """A share (or metres) as a whole number of percent (centimetres); a dash for NaN."""
    return "–" if value is None or value != value else f"{100 * value:.0f}"


START_NAMES = {"under_way": "under way", "fresh": "fresh"}


def _fmt(d: dict, key: str, pattern: str = "{:.3f}") -> str:
    value = d.get(key)
    return pattern.format(value) if value is not None and value == value else "–"


def _metres(value) -> str:
    return "none of the sweep" if value is None or value != value else f"{100 * value:.0f} cm"
