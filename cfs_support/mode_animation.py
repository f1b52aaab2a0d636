"""Animated mode shapes as self-contained HTML/JS (inline SVG, no external file, no CDN).

:func:`mode_animation_html` turns a projected line drawing (2-D nodes and
members) and one 2-D displacement field per mode into an HTML fragment: one
SVG panel per mode, grouped (e.g. a close pair side by side), animated by a
few lines of vanilla JavaScript that move every node by
``amplitude * sin(2 pi t / period) * displacement``.  Everything -- data,
drawing and script -- is inline, so the page plays offline and the fragment
can be displayed in a notebook (``IPython.display.HTML``) or written as a
standalone file (``standalone=True``).  The animation is a picture of a mode
shape, not a time simulation: every mode moves at the same display rate.

The widget exposes its state for a headless browser check: the root element
carries ``data-frame`` (frames drawn so far) and a visible frame counter;
a play/pause button toggles the motion.

The drawing is generic (any structure): the book feeds it the truth
simulators' geometry (:mod:`cfs_support.truth.drawing`) on the testbed page.
"""
from __future__ import annotations

import hashlib
import html
import json
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
import numpy.typing as npt

__all__ = ["DEFAULT_STYLES", "mode_animation_html"]

#: SVG stroke style of each member kind (colour, width in px); unknown kinds are drawn grey.
DEFAULT_STYLES: dict[str, tuple[str, float]] = {
    "ceiling": ("#555555", 2.5), "plate": ("#1f4e79", 2.0), "longeron": ("#2b2b2b", 1.4),
    "diagonal": ("#8a8a8a", 1.0), "voice_coil": ("#D55E00", 2.2), "str2_block": ("#7a4f9a", 1.3),
    "str2_strip": ("#CC79A7", 1.8),
}


def _check_drawing(nodes: np.ndarray, members: Sequence[Mapping[str, Any]]) -> None:
    if nodes.ndim != 2 or nodes.shape[1] != 2 or nodes.shape[0] == 0:
        raise ValueError(f"nodes must be an (n, 2) array of projected coordinates, got shape {nodes.shape}")
    if not np.all(np.isfinite(nodes)):
        raise ValueError("nodes contain NaN or inf")
    for k, m in enumerate(members):
        idx = list(m.get("nodes", []))
        if len(idx) < 2:
            raise ValueError(f"member {k} needs at least two nodes, got {idx}")
        bad = [i for i in idx if not (0 <= int(i) < nodes.shape[0])]
        if bad:
            raise ValueError(f"member {k} names nodes {bad} outside 0..{nodes.shape[0] - 1}")


def mode_animation_html(nodes: npt.ArrayLike, members: Sequence[Mapping[str, Any]],
                        modes: Sequence[Mapping[str, Any]], groups: Sequence[Sequence[int]] | None = None,
                        amplitude: float = 0.15, period: float = 2.0, panel_width: int = 150,
                        title: str = "", label: str = "", styles: Mapping[str, tuple[str, float]] | None = None,
                        standalone: bool = False) -> str:
    """Self-contained HTML/JS animation of mode shapes.

    Parameters
    ----------
    nodes : array_like (n, 2)
        Projected node coordinates (drawing units, vertical axis up).
    members : sequence of dict
        ``{"kind": str, "nodes": [i, j, ...]}``: a polyline through the nodes.
    modes : sequence of dict
        ``{"title": str, "subtitle": str (optional), "displacement": (n, 2)
        array}`` in drawing units per unit amplitude (e.g. scaled to a
        largest node motion of 1).
    groups : sequence of sequence of int, optional
        Mode indices (0-based) drawn side by side in one box, e.g. the close
        pairs ``[[0, 1], [2], ...]``; default one group per mode.
    amplitude : float
        Largest node motion on screen, in drawing units.
    period : float
        Seconds per cycle of the display.
    panel_width : int
        Width of one panel in px (the height follows the drawing's aspect).
    title, label : str
        Heading of the widget, and a caption line (e.g. what the drawing is
        built from).
    styles : mapping, optional
        ``kind -> (colour, stroke width)``; default :data:`DEFAULT_STYLES`.
    standalone : bool
        Return a complete HTML document instead of a fragment.

    Returns
    -------
    str
        The HTML.  No external resource is referenced.

    Raises
    ------
    ValueError
        For malformed nodes, members, modes or groups, or a non-positive
        amplitude, period or panel width.
    """
    X = np.asarray(nodes, dtype=float)
    _check_drawing(X, members)
    if not modes:
        raise ValueError("no modes to animate")
    if not (amplitude > 0 and period > 0 and panel_width > 0):
        raise ValueError(f"amplitude, period and panel_width must be positive, "
                         f"got {amplitude}, {period}, {panel_width}")
    disp = []
    for k, m in enumerate(modes):
        d = np.asarray(m.get("displacement"), dtype=float)
        if d.shape != X.shape:
            raise ValueError(f"mode {k}: displacement has shape {d.shape}, the drawing has {X.shape}")
        if not np.all(np.isfinite(d)):
            raise ValueError(f"mode {k}: displacement contains NaN or inf")
        disp.append(d)
    groups = [list(g) for g in (groups if groups is not None else [[k] for k in range(len(modes))])]
    flat = [k for g in groups for k in g]
    if not groups or any(not g for g in groups) or any(not (0 <= k < len(modes)) for k in flat):
        raise ValueError(f"groups must list mode indices 0..{len(modes) - 1}, got {groups}")
    styles = dict(DEFAULT_STYLES if styles is None else styles)

    pad = 1.15 * amplitude
    lo = X.min(axis=0) - pad
    hi = X.max(axis=0) + pad
    w, h = hi - lo
    panel_h = int(round(panel_width * h / w))

    def r(a):
        return np.round(a, 5).tolist()

    data = {
        "x": r(X[:, 0]), "y": r(X[:, 1]),
        "members": [[int(i) for i in m["nodes"]] for m in members],
        "modes": [{"dx": r(d[:, 0]), "dy": r(d[:, 1])} for d in disp],
        "amplitude": float(amplitude), "period": float(period),
    }
    payload = json.dumps(data, separators=(",", ":"))
    script_payload = payload.replace("</", "<\\/")  # never close the script element early
    uid = "modeanim-" + hashlib.sha1(payload.encode()).hexdigest()[:12]
    view = f"{lo[0]:.4f} {-hi[1]:.4f} {w:.4f} {h:.4f}"   # y flipped: drawing up = screen up

    def panel(k):
        m = modes[k]
        lines = []
        for j, mem in enumerate(members):
            colour, width = styles.get(str(mem.get("kind", "")), ("#999999", 1.0))
            lines.append(f'<polyline data-m="{j}" fill="none" stroke="{colour}" stroke-width="{width}" '
                         f'stroke-linejoin="round" stroke-linecap="round" vector-effect="non-scaling-stroke"/>')
        sub = html.escape(str(m.get("subtitle", "")))
        return (f'<figure class="modeanim-panel" data-mode="{k}">'
                f'<svg xmlns="http://www.w3.org/2000/svg" viewBox="{view}" width="{panel_width}" '
                f'height="{panel_h}" role="img" aria-label="{html.escape(str(m.get("title", "")))}">'
                + "".join(lines) + "</svg>"
                f'<figcaption><b>{html.escape(str(m.get("title", "")))}</b>'
                + (f"<br><span>{sub}</span>" if sub else "") + "</figcaption></figure>")

    boxes = "".join('<div class="modeanim-group">' + "".join(panel(k) for k in g) + "</div>" for g in groups)
    css = (f"#{uid}{{font-family:inherit;margin:0.5rem 0 1rem 0}}"
           f"#{uid} .modeanim-row{{display:flex;flex-wrap:wrap;gap:0.8rem;align-items:flex-start}}"
           f"#{uid} .modeanim-group{{display:flex;gap:0.2rem;border:1px solid #d0d7de;border-radius:6px;"
           f"padding:0.3rem;background:#fafbfc}}"
           f"#{uid} figure{{margin:0;text-align:center;font-size:0.78rem;line-height:1.2}}"
           f"#{uid} svg{{display:block;background:#fff}}"
           f"#{uid} .modeanim-bar{{display:flex;gap:0.8rem;align-items:center;font-size:0.8rem;margin:0.3rem 0}}"
           f"#{uid} button{{font-size:0.8rem;padding:0.1rem 0.6rem}}")
    # the script: find the widget by id, move every polyline's points every animation frame
    js = (
        "(function(){"
        f"var root=document.getElementById('{uid}');if(!root)return;"
        f"var D={script_payload};"
        "var n=D.x.length,frame=0,playing=true,t0=null,phase=0,last=0;"
        "var panels=root.querySelectorAll('.modeanim-panel');"
        "var counter=root.querySelector('.modeanim-frame');var btn=root.querySelector('button');"
        "function draw(){var s=D.amplitude*Math.sin(phase);"
        "panels.forEach(function(p){var M=D.modes[+p.getAttribute('data-mode')];"
        "p.querySelectorAll('polyline').forEach(function(pl){var idx=D.members[+pl.getAttribute('data-m')];"
        "var pts=[];for(var i=0;i<idx.length;i++){var j=idx[i];"
        "pts.push((D.x[j]+s*M.dx[j]).toFixed(4)+','+(-(D.y[j]+s*M.dy[j])).toFixed(4));}"
        "pl.setAttribute('points',pts.join(' '));});});"
        "frame+=1;root.setAttribute('data-frame',frame);if(counter)counter.textContent=frame;}"
        "function tick(ts){if(t0===null)t0=ts;if(playing){phase+=2*Math.PI*(ts-last)/(1000*D.period);}"
        "last=ts;if(playing)draw();window.requestAnimationFrame(tick);}"
        "if(btn)btn.addEventListener('click',function(){playing=!playing;"
        "btn.textContent=playing?'pause':'play';});"
        "phase=Math.PI/2;draw();window.requestAnimationFrame(function(ts){last=ts;tick(ts);});"
        "})();"
    )
    head = f"<div class=\"modeanim-title\"><b>{html.escape(title)}</b></div>" if title else ""
    cap = f"<div class=\"modeanim-label\">{html.escape(label)}</div>" if label else ""
    frag = (f'<div id="{uid}" class="modeanim" data-frame="0"><style>{css}</style>{head}'
            f'<div class="modeanim-bar"><button type="button">pause</button>'
            f'<span>frame <span class="modeanim-frame">0</span></span>{cap}</div>'
            f'<div class="modeanim-row">{boxes}</div><script>{js}</script></div>')
    if standalone:
        return ("<!DOCTYPE html><html><head><meta charset=\"utf-8\"><title>"
                f"{html.escape(title or 'mode shapes')}</title></head><body>{frag}</body></html>\n")
    return frag
