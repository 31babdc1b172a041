"""Draws a finished run of the benchmark again with MuJoCo's own renderer (headless,
OSMesa), beside its contact-force trace. Run by `cargo xtask render`, which installs what
this needs; reads from the results folder:

- scene.mjb: the compiled model the run used (its overrides applied);
- frames.csv: execution, t, qpos0.. at 30 frames per simulated second;
- timeseries.csv: execution, t, force_contact, force_target (the trace).

Writes render.gif (the animation), still.png (one frame) and render.json (what was drawn:
the camera, and per frame how many pixels show the pad and how much the picture varies,
from MuJoCo's segmentation rendering and the frame's own pixels; `execution` there counts
from 0, as in the CSV files, while every picture numbers executions from 1).

--camera auto (the default) faces the surface: its view makes 62 degrees with the
surface's normal (28 degrees above the surface's plane), toward the side the default
view looks from, so a tilted plate is never seen edge-on; --camera AZIMUTH,ELEVATION,DISTANCE
(degrees, degrees, metres) sets MuJoCo's free camera itself.
"""

import argparse
import csv
import io
import json
import os
import sys
import time

os.environ.setdefault("MUJOCO_GL", "osmesa")
os.environ.setdefault("PYOPENGL_PLATFORM", "osmesa")

import mujoco  # noqa: E402
import numpy as np  # noqa: E402
from PIL import Image, ImageDraw, ImageFont  # noqa: E402

TRACE_WIDTH = 480
BACKGROUND = (255, 255, 255)
AXIS = (60, 60, 60)
FORCE = (31, 119, 180)
TARGET = (214, 39, 40)
NOW = (44, 160, 44)
# A scalable font at a legible size: Pillow's default (10 px) advances a space by 2 px,
# which its hinting then swallows ("executionsend toend").
FONT = ImageFont.load_default(size=13)
# The view of the default camera (MuJoCo's free camera, degrees) and how far it stands (m).
DEFAULT_AZIMUTH, DEFAULT_ELEVATION, DEFAULT_DISTANCE = 140.0, -20.0, 1.4
# Auto camera: the angle between its view and the surface's normal (degrees).
AUTO_FROM_NORMAL = 62.0


def fail(message):
    print(f"render: {message}", file=sys.stderr)
    sys.exit(1)


def read_frames(path):
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    if len(rows) < 2:
        fail(f"{path}: no frames recorded")
    header = rows[0]
    if header[:2] != ["execution", "t"]:
        fail(f"{path}: expected the columns execution, t, qpos0, ...; found {header[:3]}")
    data = np.array([[float(v) for v in r] for r in rows[1:]])
    return data[:, 0].astype(int), data[:, 1], data[:, 2:]


def read_trace(path):
    """Contact force and target against one time axis across executions."""
    ex, t, f, target = [], [], [], []
    with open(path, newline="") as fh:
        reader = csv.DictReader(fh)
        for name in ("execution", "t", "force_contact", "force_target"):
            if name not in (reader.fieldnames or []):
                fail(f"{path}: no column `{name}`")
        for r in reader:
            ex.append(int(r["execution"]))
            t.append(float(r["t"]))
            f.append(float(r["force_contact"]))
            target.append(float(r["force_target"]))
    return np.array(ex), np.array(t), np.array(f), np.array(target)


def end_to_end(executions, times, ends):
    """Times on one axis: each execution starts where the one before it ended."""
    offsets = np.concatenate([[0.0], np.cumsum(ends)])[:-1]
    return times + offsets[executions]


def execution_ends(executions, times):
    n = executions.max() + 1
    return np.array([times[executions == e].max() if np.any(executions == e) else 0.0 for e in range(n)])


def parse_camera(spec):
    """`auto`, or (azimuth, elevation, distance) from AZIMUTH,ELEVATION,DISTANCE."""
    if spec == "auto":
        return None
    parts = spec.split(",")
    try:
        az, el, dist = (float(p) for p in parts)
    except ValueError:
        fail(f"--camera {spec!r}: expected `auto` or AZIMUTH,ELEVATION,DISTANCE (degrees, degrees, metres)")
    if not (np.isfinite(az) and -360.0 <= az <= 360.0):
        fail(f"--camera {spec!r}: the azimuth must be in [-360, 360] degrees")
    if not (-90.0 <= el <= 90.0):
        fail(f"--camera {spec!r}: the elevation must be in [-90, 90] degrees")
    if not (0.0 < dist <= 20.0):
        fail(f"--camera {spec!r}: the distance must be in (0, 20] m")
    return az, el, dist


def forward(azimuth, elevation):
    """The direction MuJoCo's free camera looks along (world), from its angles in degrees."""
    a, e = np.radians(azimuth), np.radians(elevation)
    return np.array([np.cos(e) * np.cos(a), np.cos(e) * np.sin(a), np.sin(e)])


def facing(normal):
    """Azimuth and elevation (degrees) of a view that makes AUTO_FROM_NORMAL degrees with
    the surface's outward `normal`, turned toward the side the default view looks from."""
    n = normal / np.linalg.norm(normal)
    toward = -forward(DEFAULT_AZIMUTH, DEFAULT_ELEVATION)  # from the target to the camera
    side = toward - np.dot(toward, n) * n
    if np.linalg.norm(side) < 1e-6:
        side = np.array([1.0, 0.0, 0.0]) - n[0] * n
    side /= np.linalg.norm(side)
    k = np.radians(AUTO_FROM_NORMAL)
    view = -(np.cos(k) * n + np.sin(k) * side)
    return float(np.degrees(np.arctan2(view[1], view[0]))), float(np.degrees(np.arcsin(np.clip(view[2], -1.0, 1.0))))


def camera_for(model, data, frames_q, fixed):
    """A fixed free camera looking at the middle between the surface frame and the pad, the
    same for every frame: `fixed` (azimuth, elevation, distance), or facing the surface
    as it is in the first frame (`None`, --camera auto)."""
    surface = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, "surface_frame")
    tcp = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, "tcp")
    data.qpos[:] = frames_q[0]
    mujoco.mj_forward(model, data)
    points = [data.site_xpos[surface].copy()]
    if tcp >= 0:
        points.append(data.site_xpos[tcp].copy())
    cam = mujoco.MjvCamera()
    cam.type = mujoco.mjtCamera.mjCAMERA_FREE
    cam.lookat[:] = np.mean(points, axis=0)
    if fixed is None:
        normal = data.site_xmat[surface].reshape(3, 3)[:, 2]
        cam.azimuth, cam.elevation = facing(normal)
        cam.distance = DEFAULT_DISTANCE
    else:
        cam.azimuth, cam.elevation, cam.distance = fixed
    return cam


def text(d, xy, s, fill, font=FONT):
    """Draws `s` word by word, each space at least a third of the font's size wide, so
    no space is lost; returns the x where the text ends."""
    x, y = xy
    gap = max(d.textlength(" ", font=font), 0.33 * font.size)
    for i, word in enumerate(s.split(" ")):
        if i:
            x += gap
        d.text((x, y), word, fill=fill, font=font)
        x += d.textlength(word, font=font)
    return x


def text_width(d, s, font=FONT):
    """The width `text` gives `s`."""
    gap = max(d.textlength(" ", font=font), 0.33 * font.size)
    words = s.split(" ")
    return sum(d.textlength(w, font=font) for w in words) + gap * (len(words) - 1)


def draw_trace(size, t_all, f_all, target_all, now, f_max, t_end):
    """The force trace up to `now`, the target, and a marker at `now`."""
    w, h = size
    img = Image.new("RGB", (w, h), BACKGROUND)
    d = ImageDraw.Draw(img)
    left, right, top, bottom = 50, w - 15, 48, h - 40
    d.rectangle([left, top, right, bottom], outline=AXIS)

    def xy(t, f):
        x = left + (right - left) * (t / t_end if t_end > 0 else 0.0)
        y = bottom - (bottom - top) * (f / f_max)
        return x, y

    for k in range(0, int(f_max) + 1, max(1, int(f_max // 5))):
        _, y = xy(0.0, k)
        d.line([left - 4, y, left, y], fill=AXIS)
        text(d, (left - 8 - text_width(d, f"{k} N"), y - 7), f"{k} N", AXIS)
    text(d, (left, bottom + 6), "0 s", AXIS)
    end = f"{t_end:.0f} s"
    text(d, (right - text_width(d, end), bottom + 6), end, AXIS)
    x = left + 40
    for label, colour in (("MuJoCo contact force", FORCE), ("target", TARGET), ("now", NOW)):
        x = text(d, (x, bottom + 6), label, colour) + 14
    title = "executions end to end"
    text(d, (right - text_width(d, title), 26 - 16), title, AXIS)
    shown = t_all <= now
    if np.any(shown):
        idx = np.nonzero(shown)[0]
        step = max(1, len(idx) // (right - left))
        # Each pixel column shows its largest force, so a spike is never dropped.
        cols = [idx[i : i + step] for i in range(0, len(idx), step)]
        pts = [xy(t_all[c[0]], max(0.0, min(f_max, f_all[c].max()))) for c in cols]
        if len(pts) > 1:
            d.line(pts, fill=FORCE, width=1)
        tg = [xy(t_all[c[0]], target_all[c[0]]) for c in cols]
        if len(tg) > 1:
            d.line(tg, fill=TARGET, width=1)
        i = idx[-1]
        text(d, (left, 28), f"contact force {f_all[i]:.2f} N (target {target_all[i]:.1f} N)", AXIS)
    x, _ = xy(now, 0.0)
    d.line([x, top, x, bottom], fill=NOW)
    return img


class GifStream:
    """An animated GIF written frame by frame, so memory does not grow with the run (Pillow's
    own multi-frame GIF writer keeps every frame until the end). Each frame is Pillow's
    single-frame GIF of it, its colour table moved into the frame (a local table)."""

    def __init__(self, path, size, delay_ms):
        self.file = open(path, "wb")
        self.delay = max(2, int(round(delay_ms / 10.0)))  # centiseconds
        w, h = size
        self.file.write(b"GIF89a" + w.to_bytes(2, "little") + h.to_bytes(2, "little") + bytes([0, 0, 0]))
        # Loop for ever (the NETSCAPE2.0 application extension).
        self.file.write(b"\x21\xff\x0bNETSCAPE2.0\x03\x01\x00\x00\x00")
        self.frames = 0

    def add(self, image):
        buf = io.BytesIO()
        image.save(buf, format="GIF")
        data = buf.getvalue()
        packed = data[10]
        pos = 13
        table = b""
        if packed & 0x80:
            n = 3 * (2 ** ((packed & 0x07) + 1))
            table = data[pos : pos + n]
            pos += n
        while data[pos] == 0x21:  # extensions: skip their sub-blocks
            pos += 2
            while data[pos] != 0:
                pos += data[pos] + 1
            pos += 1
        if data[pos] != 0x2C:
            raise ValueError("unexpected GIF layout from Pillow")
        descriptor = bytearray(data[pos : pos + 10])
        if table:
            descriptor[9] = (descriptor[9] & 0x40) | 0x80 | (packed & 0x07)
        end = data.rindex(b"\x3b")
        self.file.write(b"\x21\xf9\x04\x00" + self.delay.to_bytes(2, "little") + b"\x00\x00")
        self.file.write(bytes(descriptor) + table + data[pos + 10 : end])
        self.frames += 1

    def close(self):
        self.file.write(b"\x3b")
        self.file.close()


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("results")
    ap.add_argument("--fps", type=float, default=10.0)
    ap.add_argument("--width", type=int, default=640)
    ap.add_argument("--height", type=int, default=480)
    ap.add_argument("--still-at", type=float, default=0.6, help="fraction of the run (0-1)")
    ap.add_argument("--camera", default="auto", help="auto, or AZIMUTH,ELEVATION,DISTANCE (deg, deg, m)")
    args = ap.parse_args()
    fixed_camera = parse_camera(args.camera)
    folder = args.results
    for name in ("scene.mjb", "frames.csv", "timeseries.csv"):
        if not os.path.isfile(os.path.join(folder, name)):
            fail(f"{folder}: no {name} (a results folder of `cargo xtask run-scenario` has one)")
    started = time.time()
    model = mujoco.MjModel.from_binary_path(os.path.join(folder, "scene.mjb"))
    data = mujoco.MjData(model)
    f_ex, f_t, f_q = read_frames(os.path.join(folder, "frames.csv"))
    if f_q.shape[1] != model.nq:
        fail(f"frames.csv has {f_q.shape[1]} positions but scene.mjb's model has nq = {model.nq}")
    s_ex, s_t, s_f, s_target = read_trace(os.path.join(folder, "timeseries.csv"))
    ends = execution_ends(s_ex, s_t)
    ends = np.maximum(ends, execution_ends(f_ex, f_t)[: len(ends)])
    trace_t = end_to_end(s_ex, s_t, ends)
    frame_t = end_to_end(f_ex, f_t, ends)
    t_end = float(ends.sum())
    finite = s_f[np.isfinite(s_f)]
    # A run that presses nothing (the hand-over) still gets a 1 N scale.
    f_max = max(2.0 * float(np.nanmax(s_target)), float(finite.max()) if len(finite) else 0.0, 1.0) * 1.05

    pad = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, "pad_geom")
    cam = camera_for(model, data, f_q, fixed_camera)
    model.vis.global_.offwidth = max(model.vis.global_.offwidth, args.width)
    model.vis.global_.offheight = max(model.vis.global_.offheight, args.height)
    renderer = mujoco.Renderer(model, args.height, args.width)
    segmenter = mujoco.Renderer(model, args.height, args.width)
    segmenter.enable_segmentation_rendering()

    step = max(1, int(round(30.0 / args.fps)))
    chosen = list(range(0, len(f_t), step))
    still_index = chosen[min(len(chosen) - 1, int(args.still_at * len(chosen)))]
    stats = []

    def frames():
        for i in chosen:
            data.qpos[:] = f_q[i]
            mujoco.mj_forward(model, data)
            renderer.update_scene(data, camera=cam)
            rgb = renderer.render()
            segmenter.update_scene(data, camera=cam)
            seg = segmenter.render()
            pad_pixels = int(np.sum((seg[:, :, 0] == pad) & (seg[:, :, 1] == int(mujoco.mjtObj.mjOBJ_GEOM))))
            stats.append(
                {
                    "execution": int(f_ex[i]),
                    "t": float(f_t[i]),
                    "pad_pixels": pad_pixels,
                    "pixel_std": float(rgb.std()),
                }
            )
            trace = draw_trace((TRACE_WIDTH, args.height), trace_t, s_f, s_target, frame_t[i], f_max, t_end)
            img = Image.new("RGB", (args.width + TRACE_WIDTH, args.height), BACKGROUND)
            img.paste(Image.fromarray(rgb), (0, 0))
            img.paste(trace, (args.width, 0))
            # Executions are numbered from 1 where a person reads them (0-based in the CSVs).
            text(ImageDraw.Draw(img), (8, 8), f"execution {f_ex[i] + 1}, t = {f_t[i]:.2f} s", (255, 255, 255))
            if i == still_index:
                still = os.path.join(folder, "still.png.partial")
                img.save(still, format="PNG", optimize=True)
                os.replace(still, os.path.join(folder, "still.png"))
            yield img.quantize(colors=128, method=Image.Quantize.FASTOCTREE)

    gif = os.path.join(folder, "render.gif")
    partial = gif + ".partial"
    stream = GifStream(partial, (args.width + TRACE_WIDTH, args.height), 1000.0 * step / 30.0)
    # A plain line every 10 s (the command is often run where no terminal shows anything
    # else for a minute and more).
    last_line = time.time()
    try:
        for n, img in enumerate(frames(), start=1):
            stream.add(img)
            if time.time() - last_line >= 10.0:
                last_line = time.time()
                print(
                    f"render: {n} frames in {last_line - started:.0f} s",
                    file=sys.stderr,
                    flush=True,
                )
    finally:
        stream.close()
    with Image.open(partial) as check:
        gif_frames = check.n_frames
    os.replace(partial, gif)
    summary = {
        "frames": len(stats),
        "gif_frames": gif_frames,
        "fps": 30.0 / step,
        "width": args.width + TRACE_WIDTH,
        "height": args.height,
        "still_t": float(f_t[still_index]),
        "still_execution": int(f_ex[still_index]),
        "camera": {
            "mode": "auto" if fixed_camera is None else "fixed",
            "azimuth_deg": float(cam.azimuth),
            "elevation_deg": float(cam.elevation),
            "distance_m": float(cam.distance),
        },
        "pad_geom": int(pad),
        "min_pad_pixels": min(s["pad_pixels"] for s in stats),
        "min_pixel_std": min(s["pixel_std"] for s in stats),
        "seconds": time.time() - started,
        "per_frame": stats,
    }
    with open(os.path.join(folder, "render.json"), "w") as fh:
        json.dump(summary, fh, indent=1)
    print(
        f"render: camera azimuth {cam.azimuth:.1f} deg, elevation {cam.elevation:.1f} deg, distance {cam.distance:.2f} m; "
        f"{len(stats)} frames at {30.0 / step:.0f} fps in {summary['seconds']:.1f} s; "
        f"pad in view in every frame: {summary['min_pad_pixels']} pixels at least"
    )


if __name__ == "__main__":
    main()
