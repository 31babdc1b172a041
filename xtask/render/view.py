"""Replays a finished run of the benchmark in MuJoCo's own interactive viewer (the
official wheel's passive viewer), at real time. Run by `cargo xtask view NAME`, which
installs what this needs and checks for a display first; reads from the results folder:

- scene.mjb: the compiled model the run used (its overrides applied);
- frames.csv: execution, t, qpos0.. at 30 frames per simulated second;
- timeseries.csv: execution, t, force_contact, force_target (the text beside the arm).

The camera starts facing the surface (as `cargo xtask render --camera auto`) and the
viewer's side panels are hidden (Tab and Shift+Tab show them). Keys: space pauses and resumes, the right and left arrows step a frame while paused,
Backspace starts again; the viewer's own keys and mouse work as usual. The replay logic
is in replay.py (tested headless).
"""

import argparse
import os
import sys
import time

# The window draws with the display's OpenGL (GLFW), not the renderer's OSMesa.
os.environ["MUJOCO_GL"] = "glfw"
os.environ.pop("PYOPENGL_PLATFORM", None)

import mujoco  # noqa: E402
import mujoco.viewer  # noqa: E402

import render  # noqa: E402  (the camera that faces the surface, as `render --camera auto`)
import replay  # noqa: E402

# GLFW's key codes (glfw.KEY_*): the viewer passes them to the key callback.
KEY_SPACE, KEY_RIGHT, KEY_LEFT, KEY_BACKSPACE = 32, 262, 263, 259


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("folder")
    parser.add_argument("--speed", type=float, default=1.0)
    args = parser.parse_args()
    folder = args.folder
    try:
        run = replay.read_run(
            os.path.join(folder, "frames.csv"), os.path.join(folder, "timeseries.csv")
        )
    except (OSError, ValueError) as e:
        print(f"view: {e}", file=sys.stderr)
        sys.exit(1)
    model = mujoco.MjModel.from_binary_path(os.path.join(folder, "scene.mjb"))
    if len(run.positions[0]) != model.nq:
        print(f"view: frames.csv has {len(run.positions[0])} positions but scene.mjb's "
              f"model has nq = {model.nq}", file=sys.stderr)
        sys.exit(1)
    data = mujoco.MjData(model)
    clock = replay.Clock(run, args.speed)

    def key(code):
        if code == KEY_SPACE:
            clock.toggle_pause()
        elif code == KEY_RIGHT:
            clock.step(1)
        elif code == KEY_LEFT:
            clock.step(-1)
        elif code == KEY_BACKSPACE:
            clock.run_time = 0.0

    start = render.camera_for(model, data, run.positions, None)
    with mujoco.viewer.launch_passive(
        model, data, key_callback=key, show_left_ui=False, show_right_ui=False
    ) as viewer:
        with viewer.lock():
            viewer.cam.lookat[:] = start.lookat
            viewer.cam.azimuth, viewer.cam.elevation = start.azimuth, start.elevation
            viewer.cam.distance = start.distance
        while viewer.is_running():
            i = clock.tick(time.monotonic())
            data.qpos[:] = run.positions[i]
            mujoco.mj_forward(model, data)
            left, right = clock.overlay()
            viewer.set_texts((None, mujoco.mjtGridPos.mjGRID_TOPLEFT, left, right))
            viewer.sync()
            time.sleep(1.0 / 60.0)


if __name__ == "__main__":
    main()
