"""Pictures of runs (matplotlib, Agg backend: no display needed)."""

from __future__ import annotations

import numpy as np

from .atomic import atomic_write
from .kind import Kind


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _scale_bar(ax, length_mm, label):
    x0, x1 = ax.get_xlim()
    y0, y1 = ax.get_ylim()
    bx = x0 + 0.05 * (x1 - x0)
    by = y0 + 0.06 * (y1 - y0)
    ax.plot([bx, bx + length_mm], [by, by], color="black", lw=3)
    ax.text(bx + 0.5 * length_mm, by + 0.02 * (y1 - y0), label, ha="center", va="bottom", fontsize=9)


#: The two views: (horizontal axis, vertical axis, title) of the jets' plane seen along z and
#: of the sheet seen along y.
VIEWS = [(0, 1, "jets' plane, looking along z"), (0, 2, "sheet, looking along y")]
_LIQUID = np.array([0.22, 0.47, 0.80])


def _surface_image(points, triangles, i, j, lims, shape):
    """A shaded picture of a triangle mesh seen along the axis out of the (i, j) plane (the
    viewer on the side of e_i × e_j): an RGBA array of ``shape`` (rows, columns) spanning
    ``lims`` ((lo, hi) on i and on j), transparent where no triangle is. Each visible triangle
    (facing the viewer: the mesh is oriented outward) is sampled at points finer than a pixel,
    and each pixel keeps the sample nearest the viewer (a z-buffer), lit by a diffuse light
    from the upper left and a specular highlight."""
    v = np.asarray(points, dtype=float)
    t = np.asarray(triangles, dtype=np.int64)
    out = np.cross(np.eye(3)[i], np.eye(3)[j])
    img = np.zeros((*shape, 4))
    if len(t) == 0:
        return img
    a, b, c = v[t[:, 0]], v[t[:, 1]], v[t[:, 2]]
    n = np.cross(b - a, c - a)
    n /= np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-300)
    seen = n @ out > 0
    a, b, c, n = a[seen], b[seen], c[seen], n[seen]
    (x0, x1), (y0, y1) = lims
    rows, cols = shape
    pixel = min((x1 - x0) / cols, (y1 - y0) / rows)
    # Samples closer than a pixel on (nearly) every triangle: the 99th percentile of an edge's
    # length sets the subdivision (the longest edge, of a few slivers, doubled the cost).
    edge = np.percentile(np.linalg.norm(b - a, axis=1), 99) if len(a) else 0.0
    level = int(min(8, max(1, np.ceil(edge / pixel))))
    # Barycentric centroids of the level² sub-triangles.
    bary = [((p + 1 / 3) / level, (q + 1 / 3) / level) for p in range(level) for q in range(level - p)]
    bary += [((p + 2 / 3) / level, (q + 2 / 3) / level) for p in range(level) for q in range(level - p - 1)]
    k = 3 - i - j
    sign = out[k]
    coords = []
    for axis in (i, j, k):
        a_, ab, ac = a[:, axis], b[:, axis] - a[:, axis], c[:, axis] - a[:, axis]
        coords.append(np.concatenate([a_ + u * ab + w * ac for u, w in bary]))
    col = np.floor((coords[0] - x0) * (cols / (x1 - x0))).astype(np.int64)
    row = np.floor((coords[1] - y0) * (rows / (y1 - y0))).astype(np.int64)
    flat, depth = row * cols + col, sign * coords[2]
    tri = np.tile(np.arange(len(a)), len(bary))
    inside = (col >= 0) & (col < cols) & (row >= 0) & (row < rows)
    if not inside.all():
        flat, depth, tri = flat[inside], depth[inside], tri[inside]
    if len(flat) == 0:
        return img
    # One sort on pixel + (a fraction that falls with depth): each pixel's first sample is the
    # one nearest the viewer (one float key sorts faster than np.lexsort's two).
    near = (depth.max() - depth) / max(float(np.ptp(depth)), 1e-300) * 0.999
    order = np.argsort(flat + near)
    sorted_flat = flat[order]
    first = np.ones(len(order), dtype=bool)
    first[1:] = sorted_flat[1:] != sorted_flat[:-1]
    keep = order[first]
    nn = n[tri[keep]]
    light = 0.35 * np.eye(3)[j] - 0.35 * np.eye(3)[i] + 0.87 * out
    light /= np.linalg.norm(light)
    half = (light + out) / np.linalg.norm(light + out)
    diffuse = np.clip(nn @ light, 0.0, 1.0)[:, None]
    specular = np.clip(nn @ half, 0.0, 1.0)[:, None] ** 40
    rgb = np.clip(_LIQUID * (0.3 + 0.7 * diffuse) + 0.6 * specular, 0.0, 1.0)
    img.reshape(-1, 4)[flat[keep], :3] = rgb
    img.reshape(-1, 4)[flat[keep], 3] = 1.0
    return img


def _limits(points, pad=1.0):
    """(lo, hi) per axis of points (mm), padded."""
    x = np.asarray(points)
    return [(x[:, a].min() - pad, x[:, a].max() + pad) if len(x) else (-1.0, 1.0) for a in range(3)]


def _image_shape(lims, i, j, width):
    (x0, x1), (y0, y1) = lims[i], lims[j]
    return max(1, round(width * (y1 - y0) / (x1 - x0))), width


def _view_axes(ax, lims, i, j, name):
    """One of the two views' axes: limits ``lims`` ((lo, hi) per axis, mm) on axes i and j,
    equal aspect, labels, ``name`` as the title and a 5 mm scale bar."""
    ax.set_xlim(*lims[i])
    ax.set_ylim(*lims[j])
    ax.set_aspect("equal")
    ax.set_xlabel(f"{'xyz'[i]} (mm)")
    ax.set_ylabel(f"{'xyz'[j]} (mm)")
    ax.set_title(name)
    _scale_bar(ax, 5.0, "5 mm")


def jet_views(mesh, path, title="", vmax=None, surface=None):
    """PNG of the paper's two views of a jets frame (a meshio.Mesh): looking along z at the
    jets' plane (x-y), and looking along y at the sheet (x-z), with a scale bar. With
    ``surface`` (the frame's liquid surface, a triangle meshio.Mesh: ``sphjet.surface``), the
    shaded surface; without it, the fluid particles coloured by speed. Written atomically."""
    if surface is not None:
        return _surface_views(surface, path, title)
    plt = _pyplot()
    kind = np.asarray(mesh.point_data["kind"]).ravel()
    fluid = kind == Kind.FLUID
    x = np.asarray(mesh.points)[fluid] * 1e3
    speed = np.linalg.norm(np.asarray(mesh.point_data["velocity"])[fluid], axis=1)
    fig, axes = plt.subplots(1, 2, figsize=(13, 5.5), constrained_layout=True)
    vmax = vmax or (np.percentile(speed, 99.5) if len(speed) else 1.0)
    sc = None
    for ax, (i, j), name in zip(axes, [(0, 1), (0, 2)], ["jets' plane, looking along z", "sheet, looking along y"]):
        order = np.argsort(x[:, 3 - i - j]) if len(x) else slice(None)
        sc = ax.scatter(x[order, i], x[order, j], c=speed[order], s=0.6, cmap="viridis", vmin=0, vmax=vmax, linewidths=0)
        ax.set_aspect("equal")
        ax.set_xlabel(f"{'xyz'[i]} (mm)")
        ax.set_ylabel(f"{'xyz'[j]} (mm)")
        ax.set_title(name)
        if len(x):
            pad = 1.0
            ax.set_xlim(x[:, i].min() - pad, x[:, i].max() + pad)
            ax.set_ylim(x[:, j].min() - pad, x[:, j].max() + pad)
        _scale_bar(ax, 5.0, "5 mm")
    fig.colorbar(sc, ax=axes, label="speed (m/s)", shrink=0.8)
    if title:
        fig.suptitle(title)
    _save(fig, path)
    plt.close(fig)


def _surface_views(surface, path, title, width=560):
    from .io import triangles

    plt = _pyplot()
    x = np.asarray(surface.points, dtype=float) * 1e3
    tri = triangles(surface)
    lims = _limits(x)
    fig, axes = plt.subplots(1, 2, figsize=(13, 5.5), constrained_layout=True)
    for ax, (i, j, name) in zip(axes, VIEWS):
        img = _surface_image(x, tri, i, j, (lims[i], lims[j]), _image_shape(lims, i, j, width))
        ax.imshow(img, origin="lower", extent=(*lims[i], *lims[j]), interpolation="nearest")
        _view_axes(ax, lims, i, j, f"{name} (surface)")
    if title:
        fig.suptitle(title)
    _save(fig, path)
    plt.close(fig)


def pick_frames(n_frames, max_frames=40):
    """The frame numbers an animation of ``n_frames`` frames draws: at most ``max_frames``,
    evenly spread, the first and the last included."""
    if n_frames <= 0:
        return np.zeros(0, dtype=int)
    return np.unique(np.linspace(0, n_frames - 1, min(max_frames, n_frames)).round().astype(int))


def jet_animation(out_dir, path, max_frames=40, fps=8, frames=None, surfaces=None):
    """GIF of the two views over a run's frames (at most ``max_frames``, evenly picked:
    :func:`pick_frames`), on fixed axes and a fixed speed scale so the sheet's growth reads
    from frame to frame. ``frames``: the run's (time, mesh) pairs when the caller has read
    them (default: read from ``out_dir``). ``surfaces``: {frame number: surface mesh}, to draw
    the shaded surfaces instead of the particles (at most ``max_frames`` of them, evenly
    picked). Written atomically; returns the number of frames drawn."""
    from .io import read_frames

    plt = _pyplot()
    frames = list(read_frames(out_dir)) if frames is None else frames
    if not frames:
        return 0
    if surfaces is not None:
        keys = np.array(sorted(surfaces))
        return _surface_animation(path, frames, keys[pick_frames(len(keys), max_frames)], surfaces, fps)
    pick = pick_frames(len(frames), max_frames)
    # Axes and colour scale from the last frame, which holds the largest sheet.
    last = frames[-1][1]
    fluid_last = np.asarray(last.point_data["kind"]).ravel() == Kind.FLUID
    xl = np.asarray(last.points)[fluid_last] * 1e3
    vl = np.linalg.norm(np.asarray(last.point_data["velocity"])[fluid_last], axis=1)
    vmax = float(np.percentile(vl, 99.5)) if len(vl) else 1.0
    lims = [(xl[:, a].min() - 1.0, xl[:, a].max() + 1.0) if len(xl) else (-1.0, 1.0) for a in range(3)]
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.6), constrained_layout=True)
    views = [(0, 1), (0, 2)]
    # The axes are fixed, so each view's artists are made once and each frame only moves the
    # points: clearing and redrawing the axes and the layout per frame took most of the time.
    dots = []
    for ax, (i, j), name in zip(axes, views, ["jets' plane (along z)", "sheet (along y)"]):
        dots.append(ax.scatter([], [], c=[], s=0.5, cmap="viridis", vmin=0, vmax=vmax, linewidths=0))
        _view_axes(ax, lims, i, j, name)
    title = fig.suptitle(f"t = {frames[pick[-1]][0] * 1e3:.2f} ms, speed 0 to {vmax:.1f} m/s (viridis)")

    def frame(k):
        t, mesh = frames[k]
        fluid = np.asarray(mesh.point_data["kind"]).ravel() == Kind.FLUID
        x = np.asarray(mesh.points)[fluid] * 1e3
        speed = np.linalg.norm(np.asarray(mesh.point_data["velocity"])[fluid], axis=1)
        for dot, (i, j) in zip(dots, views):
            order = np.argsort(x[:, 3 - i - j])
            dot.set_offsets(x[order][:, [i, j]])
            dot.set_array(speed[order])
        title.set_text(f"t = {t * 1e3:.2f} ms, speed 0 to {vmax:.1f} m/s (viridis)")

    return _write_gif(fig, path, fps, pick, frame)


def _write_gif(fig, path, fps, keys, frame):
    """The GIF at ``path`` (written atomically) of ``fig`` after ``frame(k)`` for each of
    ``keys``; the layout is fixed first, so a frame only changes artists. Closes ``fig``."""
    from matplotlib.animation import PillowWriter

    plt = _pyplot()
    fig.canvas.draw()
    fig.set_layout_engine("none")
    writer = PillowWriter(fps=fps)

    def draw(tmp):
        with writer.saving(fig, str(tmp), dpi=80):
            for k in keys:
                frame(k)
                writer.grab_frame()

    try:
        atomic_write(path, draw)
    finally:
        plt.close(fig)
    return len(keys)


def _surface_animation(path, frames, pick, surfaces, fps, width=400):
    """:func:`jet_animation` of the surfaces: each frame's two views as shaded images."""
    from .io import triangles

    plt = _pyplot()
    last = surfaces[int(pick[-1])]
    lims = _limits(np.asarray(last.points, dtype=float) * 1e3)
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.6), constrained_layout=True)
    images = []
    for ax, (i, j, _), name in zip(axes, VIEWS, ["jets' plane (along z)", "sheet (along y)"]):
        shape = _image_shape(lims, i, j, width)
        images.append(ax.imshow(np.zeros((*shape, 4)), origin="lower", extent=(*lims[i], *lims[j]), interpolation="nearest"))
        _view_axes(ax, lims, i, j, name)
    title = fig.suptitle(f"t = {frames[pick[-1]][0] * 1e3:.2f} ms, liquid surface")

    def frame(k):
        s = surfaces[int(k)]
        x = np.asarray(s.points, dtype=float) * 1e3
        tri = triangles(s)
        for im, (i, j, _) in zip(images, VIEWS):
            im.set_data(_surface_image(x, tri, i, j, (lims[i], lims[j]), im.get_array().shape[:2]))
        title.set_text(f"t = {frames[k][0] * 1e3:.2f} ms, liquid surface")

    return _write_gif(fig, path, fps, pick, frame)


def _save(fig, path):
    """``fig`` as the image at ``path`` (its format from the suffix), written atomically."""
    atomic_write(path, lambda tmp: fig.savefig(tmp, dpi=110))


def speed_error_plot(records, path, title):
    """Log-log wall time against error, one point per run (validation reports)."""
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(6, 4.5), constrained_layout=True)
    for r in records:
        ax.loglog(r["wall_seconds"], r["error"], "o")
        ax.annotate(str(r.get("resolution", "")), (r["wall_seconds"], r["error"]), fontsize=8)
    ax.set_xlabel("wall time (s)")
    ax.set_ylabel("error")
    ax.set_title(title)
    _save(fig, path)
    plt.close(fig)


def sweep_plot(table, x, y, path, hue=None, title="", logx=False, logy=False, xlabel=None, ylabel=None):
    """A collected value ``y`` against a swept key ``x`` from a sweep's results table (a
    pandas DataFrame, as ``sphjet.sweep`` returns it), one line per value of ``hue``;
    only completed runs. Written to ``path`` (PNG)."""
    for col in (x, y, hue):
        if col is not None and col not in table.columns:
            raise ValueError(f"sweep_plot: no column `{col}` in the table; expected one of {', '.join(map(str, table.columns))}")
    done = table[table["status"] == "completed"] if "status" in table.columns else table
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(6, 4.5), constrained_layout=True)
    groups = [(None, done)] if hue is None else list(done.groupby(hue, sort=True))
    for key, g in groups:
        g = g.sort_values(x)
        ax.plot(g[x], g[y], "o-", label=None if hue is None else f"{hue} = {key}")
    if logx:
        ax.set_xscale("log")
    if logy:
        ax.set_yscale("log")
    ax.set_xlabel(xlabel or x)
    ax.set_ylabel(ylabel or y)
    if hue is not None:
        ax.legend(fontsize=8)
    ax.set_title(title or f"{y} against {x}")
    _save(fig, path)
    plt.close(fig)
    return path


def spray_figure(section, rows, frame, plane, path, title="", taylor=None):
    """PNG of a run's spray (``spray.png``): the resolved drops' number and volume
    distributions over the window with their gamma and Rosin–Rammler fits, and the face-on
    view of the last frame's post-impingement liquid in the sheet plane with the intact
    sheet's mean edge r(φ) over the window (and ``taylor``: (φ, r) of Taylor's rim, when the
    scene has one). ``section`` and ``rows`` are :func:`sphjet.analysis.spray.analyse_run`'s.
    Written atomically."""
    from scipy import stats

    from ._core import POST_IMPINGEMENT
    from .analysis import spray

    plt = _pyplot()
    fig, axes = plt.subplots(1, 3, figsize=(16, 5), constrained_layout=True)
    col = {name: i for i, name in enumerate(spray.DROP_COLUMNS)}
    t_min, t_max = section["window"]
    sel = (rows[:, col["time"]] >= t_min) & (rows[:, col["time"]] <= t_max * (1 + 1e-12)) & (rows[:, col["intact"]] == 0)
    sel &= rows[:, col["n_particles"]] >= section["min_particles"]
    d = rows[sel, col["diameter"]] * 1e3
    v = rows[sel, col["volume"]]
    ax_n, ax_v, ax_f = axes
    if len(d) >= 2 and np.ptp(d) > 0:
        edges = np.linspace(0.0, d.max() * 1.05, 25)
        ax_n.hist(d, bins=edges, density=True, color="tab:blue", alpha=0.6, label=f"{len(d)} resolved drops")
        a, s = spray.fit_gamma(d)
        grid = np.linspace(edges[1] * 0.1, edges[-1], 200)
        ax_n.plot(grid, stats.gamma.pdf(grid, a, scale=s), "k-", label=f"gamma fit (shape {a:.1f})")
        ax_v.hist(d, bins=edges, weights=v / v.sum() / np.diff(edges)[0], color="tab:orange", alpha=0.6, label="volume")
        rr = section.get("drops", {}).get("rosin_rammler")
        if rr:
            x, q = rr["X"] * 1e3, rr["q"]
            ax_v.plot(grid, q / x * (grid / x) ** (q - 1) * np.exp(-((grid / x) ** q)), "k-", label=f"Rosin–Rammler X = {x:.2f} mm, q = {q:.1f}")
        d32 = section.get("drops", {}).get("D32")
        if d32:
            for ax in (ax_n, ax_v):
                ax.axvline(d32 * 1e3, color="tab:red", ls="--", lw=1, label=f"D32 = {d32 * 1e3:.2f} mm")
    else:
        for ax in (ax_n, ax_v):
            ax.text(0.5, 0.5, "fewer than 2 resolved drops", ha="center", va="center", transform=ax.transAxes)
    dx_mm = section["dx"] * 1e3
    for ax, what in ((ax_n, "number"), (ax_v, "volume")):
        ax.axvline(3 * dx_mm, color="grey", ls=":", lw=1, label="3 Δx")
        ax.set_xlabel("drop diameter (mm)")
        ax.set_ylabel(f"{what} density (1/mm)")
        ax.legend(fontsize=8)
    ax_n.set_title(f"drops of at least {section['min_particles']} particles, {t_min * 1e3:.1f}-{t_max * 1e3:.1f} ms")
    ax_v.set_title("volume-weighted")
    pd_ = frame.point_data
    keep = (np.asarray(pd_["kind"]).ravel() == Kind.FLUID) & ((np.asarray(pd_["flags"]).ravel() & POST_IMPINGEMENT) > 0)
    p = np.asarray(frame.points, dtype=float)[keep] - plane.centre
    ax_f.scatter(p @ plane.e1 * 1e3, p @ plane.e2 * 1e3, s=0.4, c="tab:blue", linewidths=0, alpha=0.5)
    edge = section.get("edge")
    if edge:
        phi = np.radians(edge["phi_deg"])
        r = np.array([np.nan if x is None else x for x in edge["radius_mean"]]) * 1e3
        ax_f.plot(r * np.cos(phi), r * np.sin(phi), "k.-", lw=1, label="intact sheet's edge (mean)")
    if taylor is not None:
        phi, r = taylor
        ax_f.plot(r * np.cos(phi) * 1e3, r * np.sin(phi) * 1e3, "r--", lw=1, label="Taylor's rim")
    ax_f.set_aspect("equal")
    ax_f.set_xlabel("along the sheet, e1 (mm)")
    ax_f.set_ylabel("across, e2 (mm)")
    ax_f.set_title("sheet plane, last frame")
    ax_f.legend(fontsize=8, loc="upper left")
    if title:
        fig.suptitle(title)
    _save(fig, path)
    plt.close(fig)
