"""The report's index.html: the table, plots and images in one page (inline JS and CSS).
"""

from __future__ import annotations

import html

from cg4render.tools.compare.assemble import Report
from cg4render.tools.compare.report import _fmt

INDEX_SCRIPT = """
window.addEventListener("load", function () {
  var ok = 0, bad = [];
  for (var i = 0; i < document.images.length; i++) {
    var im = document.images[i];
    if (im.complete && im.naturalWidth > 0) { ok++; } else { bad.push(im.getAttribute("src")); }
  }
  document.body.setAttribute("data-images-loaded", ok);
  document.body.setAttribute("data-images-broken", bad.length);
  var s = document.getElementById("image-status");
  s.textContent = bad.length ? bad.length + " image(s) failed to load: " + bad.join(", ")
                             : "all " + ok + " images loaded";
  s.className = bad.length ? "broken" : "ok";
});
"""


INDEX_STYLE = """
body { font-family: system-ui, sans-serif; margin: 1.5em; color: #222; }
h2 { margin-top: 1.5em; border-bottom: 1px solid #ccc; }
.sheet { display: flex; flex-wrap: wrap; gap: 12px; }
figure { margin: 0; padding: 8px; border: 1px solid #ddd; border-radius: 4px; width: 330px; }
figure.failed { background: #fee; }
figure img { width: 160px; image-rendering: pixelated; background: #000; }
img.plot { max-width: 100%; }
figcaption { font-size: 12px; }
table.figs { font-size: 12px; border-collapse: collapse; }
table.figs td { padding: 0 6px 0 0; }
#image-status.broken { color: #b00; font-weight: bold; }
.meta { font-size: 12px; color: #555; }
"""


def index_html(report: Report, plots) -> str:
    """The contact sheet: every image, its difference against the reference, its figures."""
    e = html.escape
    env = report.meta.get("environment", {})
    m, v = env.get("machine", {}), env.get("versions", {})
    out = ["<!doctype html>", '<html lang="en"><head><meta charset="utf-8">',
           "<title>cg4render compare</title>", f"<style>{INDEX_STYLE}</style></head>",
           "<body>", "<h1>cg4render compare</h1>",
           f'<p class="meta">{e(report.meta.get("reference_description", ""))}<br>'
           f'{e(m.get("node", ""))}, {e(m.get("system", ""))} {e(m.get("processor", ""))}, '
           f'{e(str(m.get("cpus", "")))} cpus, Python {e(m.get("python", ""))}; '
           + ", ".join(f"{e(k)} {e(str(x))}" for k, x in v.items()) + "</p>",
           '<p id="image-status">checking images...</p>']
    for name in plots:
        out.append(f'<p><img src="{e(name)}" alt="{e(name)}" class="plot"></p>')
    scenes = list(dict.fromkeys(r["scene"] for r in report.rows))
    for scene in scenes:
        out.append(f"<h2>{e(scene)}</h2>")
        for ref in report.references:
            if ref["scene"] in (scene, "*") and ref.get("image"):
                out.append(f'<figure><img src="{e(ref["image"])}" alt="reference">'
                           f"<figcaption>reference {e(ref['key'])}</figcaption></figure>")
            elif ref["scene"] == scene:
                out.append(f'<p class="broken">reference failed: {e(ref.get("error", ""))}</p>')
        out.append('<div class="sheet">')
        for r in (r for r in report.rows if r["scene"] == scene):
            if r["status"] != "ok":
                out.append(f'<figure class="failed"><figcaption><b>{e(r["key"])}</b><br>'
                           f"FAILED: {e(r['error'])}</figcaption></figure>")
                continue
            imgs = f'<img src="{e(r["image"])}" alt="{e(r["key"])}">'
            if r.get("diff_image"):
                imgs += (f' <img src="{e(r["diff_image"])}" alt="difference" '
                         f'title="|image - reference| x {r["diff_gain"]:.3g} (sRGB)">')
            t = r["times"]["total"]
            prim = r.get("prim_diff_share")
            figs = [("time", f"{t['median']:.4f} s ({t['min']:.4f}-{t['max']:.4f}, "
                             f"{r['repeat']} runs)"),
                    ("visibility", f"{r['times']['visibility']['median']:.4f} s"),
                    ("shading", f"{r['times']['shading']['median']:.4f} s"),
                    ("triangles", str(r["counts"].get("triangles", ""))),
                    ("fragments", str(r["counts"].get("fragments", ""))),
                    ("samples", f"{r['samples']} {r['aa']}".strip()),
                    ("RMSE", _fmt(r.get("rmse"), ".3e")),
                    ("RMSE edge", _fmt(r.get("rmse_edge"), ".3e")),
                    ("RMSE interior", _fmt(r.get("rmse_interior"), ".3e")),
                    ("PSNR", _fmt(r.get("psnr"), ".2f")),
                    ("max error", _fmt(r.get("max_error"), ".4f")),
                    ("mean FLIP", _fmt(r.get("flip_mean"), ".4f")),
                    ("prim ≠ z-buffer", "-" if prim is None else f"{100 * prim:.2f} %")]
            rows = "".join(f"<tr><td>{e(a)}</td><td>{e(b)}</td></tr>" for a, b in figs)
            out.append(f"<figure>{imgs}<figcaption><b>{e(r['key'])}</b>"
                       f'<table class="figs">{rows}</table></figcaption></figure>')
        out.append("</div>")
    out.append(f"<script>{INDEX_SCRIPT}</script></body></html>")
    return "\n".join(out) + "\n"
