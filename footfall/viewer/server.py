"""The browser side of `footfall view`: a Viser server that draws a `LiveWalk` and turns the page's
controls into its commands: the sliders and the turn keys (J / L) give velocity commands, a click
on the ground a goal to walk to, an uploaded file a footstep plan (session.py walks both).

Threads: Viser calls the controls' callbacks on its own thread; they only queue an action, and the
simulation thread applies the queue before its next control step, so every control acts within
one control period and the walk is only ever touched by one thread. All browser tabs share the
one scene and the one robot.
"""

from __future__ import annotations

import contextlib
import io
import queue
import threading
import time
from typing import Callable

import numpy as np
import viser

from footfall.errors import FootfallError, UsageError
from footfall.robot.scaling import IMPULSE
from footfall.sim.state import LEFT, RIGHT
from footfall.viewer.follow import FollowCamera
from footfall.viewer.geometry import RobotPoser
from footfall.viewer.session import LiveWalk, TerrainChoice, plan_from_upload, planner_switches, terrain_levels

FRAME_HZ = 25.0  # scene updates per second of simulated time
READOUT_HZ = 5.0
ROBOT_RGB = (235, 130, 40)  # where the model gives a geom no colour of its own
DEFAULT_RGBA = (0.5, 0.5, 0.5, 1.0)  # MuJoCo's colour for a geom without one
TARGET_RGB = {RIGHT: (230, 25, 25), LEFT: (25, 75, 240)}  # as in the GIFs
FOOT_BOX_M = (0.09, 0.04)  # a target's and a plan footprint's outline on the ground
FOOTPRINT_OPACITY = 0.35  # under the solid targets that walk over them
TURN_STEP_RADPS = 0.05  # the turn slider's step, and one press of J or L
TURN_KEYS = {"J": +1, "L": -1}  # left, right: W A S D Q E and the arrows move Viser's camera
CAMERA_OFFSET_M = np.array([-0.8, -1.0, 0.45])  # behind and to the right of the robot
LOOK_AT_HEIGHT = 0.7  # the camera's target above the robot's feet, of its nominal base height


def _terrain_label(kind: str, level_m: float) -> str:
    return "flat" if kind == "flat" else f"{kind} {100 * level_m:g} cm"


def ground_point(origin, direction) -> tuple[float, float] | None:
    """Where a click's ray meets the ground plane z = 0, (x, y) world; None above the horizon.
    The goal is a place, so a rough course's few centimetres are not traced."""
    (ox, oy, oz), (dx, dy, dz) = origin, direction
    if dz >= -1e-9 or oz <= 0:
        return None
    t = -oz / dz
    return ox + t * dx, oy + t * dy


class ViewServer:
    def __init__(self, walk: LiveWalk, host: str = "127.0.0.1", port: int = 8080):
        self.walk = walk
        with contextlib.redirect_stdout(io.StringIO()):  # Viser prints a banner of its own; the command prints the URL
            self.server = viser.ViserServer(host=host, port=port, verbose=False)
        if self.server.get_port() != port:  # Viser moves on to a free port rather than fail
            self.server.stop()
            raise UsageError(f"--port {port}: in use; choose another with --port")
        self.server.scene.set_up_direction("+z")
        self._actions: queue.SimpleQueue[Callable[[], None]] = queue.SimpleQueue()
        self._stop = threading.Event()
        self.paused, self._single_steps = False, 0
        self.error: str | None = None  # the last control that could not be applied
        self.real_time_factor, self.measured_rtf = 1.0, 0.0
        self._poser = RobotPoser(walk.policy.robot)
        self._base_xy = np.zeros(2)
        self._terrains = {_terrain_label(kind, level): TerrainChoice(kind, level if kind == "rough" else 0.0,
                                                                     level if kind == "gaps" else 0.0)
                          for kind, levels in terrain_levels(walk.policy).items() for level in levels}
        self._build_scene()
        self._build_controls()
        home = self._look_at()
        self.server.initial_camera.position, self.server.initial_camera.look_at = home + CAMERA_OFFSET_M, home
        self._follow: dict[int, FollowCamera] = {}  # per client: made as its tab connects, dropped with it
        self.server.on_client_connect(self._on_connect)
        self.server.on_client_disconnect(lambda client: self._follow.pop(client.client_id, None))
        self._thread = threading.Thread(target=self._run, name="footfall-view-sim", daemon=True)

    # --- scene -------------------------------------------------------------------------------
    def _build_scene(self) -> None:
        scene = self.server.scene
        self._draw_ground()
        self._geoms = []
        for k, part in enumerate(self._poser.parts):
            rgb = ROBOT_RGB if part.rgba == DEFAULT_RGBA else tuple(int(255 * c) for c in part.rgba[:3])
            self._geoms.append(scene.add_mesh_simple(f"/robot/{k}_{part.name}", part.vertices, part.faces, color=rgb,
                                                     side="double"))
        self._targets = {foot: scene.add_box(f"/targets/{'right' if foot == RIGHT else 'left'}", color=rgb,
                                             dimensions=(*FOOT_BOX_M, 0.004)) for foot, rgb in TARGET_RGB.items()}
        self.footprints: list = []  # the plan's, one box per footstep
        self._footprints_drawn: list[tuple[int, float, float, float]] = []
        # one set of markers per foot, coloured once (a marker re-coloured as touchdowns shift flickers)
        self._touchdowns = {foot: [scene.add_box(f"/touchdowns/{foot}_{k}", color=rgb, dimensions=(0.04, 0.04, 0.002),
                                                 cast_shadow=False, visible=False)
                                   for k in range(self.walk.touchdowns.maxlen)]
                            for foot, rgb in TARGET_RGB.items()}

    def _draw_ground(self) -> None:
        scene = self.server.scene
        terrain = self.walk.terrain
        if terrain is None:
            self._ground = scene.add_grid("/ground", cell_size=0.5, section_size=1.0, infinite_grid=True,
                                          plane_color=(225, 228, 232), plane_opacity=1.0, position=(0, 0, -0.001))
            return
        # the height field at no finer than 5 cm: enough for 10 cm blocks and trench edges
        stride = max(1, int(round(0.05 / terrain.cell_m)))
        h = terrain.heights_m[::stride, ::stride]
        ys, xs = np.meshgrid(np.arange(h.shape[0]) * terrain.cell_m * stride + terrain.origin_xy[1],
                             np.arange(h.shape[1]) * terrain.cell_m * stride + terrain.origin_xy[0], indexing="ij")
        verts = np.stack([xs, ys, h], -1).reshape(-1, 3).astype(np.float32)
        rows, cols = h.shape
        idx = np.arange(rows * cols).reshape(rows, cols)
        a, b, c, d = idx[:-1, :-1], idx[:-1, 1:], idx[1:, :-1], idx[1:, 1:]
        faces = np.concatenate([np.stack([a, b, d], -1).reshape(-1, 3), np.stack([a, d, c], -1).reshape(-1, 3)])
        self._ground = scene.add_mesh_simple("/ground", verts, faces.astype(np.int32), color=(200, 204, 210),
                                             flat_shading=True, side="double")

    def _draw(self) -> None:
        walk = self.walk
        state = walk.state()
        positions, quats = self._poser.poses(state)
        targets, swing = walk.targets(), walk.swing_foot()
        with self.server.atomic():
            for handle, p, q in zip(self._geoms, positions, quats):
                handle.position, handle.wxyz = p, q
            for foot, handle in self._targets.items():
                x, y, yaw = targets[foot]
                handle.position = (x, y, self._ground_z(x, y) + 0.003)
                handle.wxyz = (np.cos(yaw / 2), 0.0, 0.0, np.sin(yaw / 2))
                handle.opacity = 1.0 if foot == swing else 0.45  # the swing foot's target is the one being tracked
            for foot, markers in self._touchdowns.items():
                down = [t[1:] for t in walk.touchdowns if t[0] == foot]
                for handle, point in zip(markers, down + [None] * len(markers)):
                    handle.visible = point is not None
                    if point is not None:  # on the ground under the sole (the sole itself sinks in a little)
                        x, y, _ = point
                        handle.position = (x, y, self._ground_z(x, y) + 0.002)
            self._draw_footprints()
            self._base_xy = state.base_pos[0, :2].numpy().astype(float)
            look_at = self._look_at()
            for client in self.server.get_clients().values():
                # Viser lists a client before its connect handler has run: that handler places it first
                follow = self._follow.get(client.client_id)
                if follow is None:
                    continue
                position = follow.position(client.camera.position, client.camera.look_at, look_at)
                if position is None:  # the client has not shown the last move yet
                    continue
                # Viser moves the target with the camera when the position is set, so the position goes first
                client.camera.position = position
                client.camera.look_at = look_at

    def _draw_footprints(self) -> None:
        prints = self.walk.footprints()
        if prints == self._footprints_drawn:
            return
        for handle in self.footprints:
            handle.remove()
        self.footprints = [
            self.server.scene.add_box(f"/plan/{k}_{'right' if foot == RIGHT else 'left'}", color=TARGET_RGB[foot],
                                      dimensions=(*FOOT_BOX_M, 0.002), opacity=FOOTPRINT_OPACITY, cast_shadow=False,
                                      position=(x, y, self._ground_z(x, y) + 0.001),
                                      wxyz=(np.cos(yaw / 2), 0.0, 0.0, np.sin(yaw / 2)))
            for k, (foot, x, y, yaw) in enumerate(prints)]
        self._footprints_drawn = prints

    def _ground_z(self, x: float, y: float) -> float:
        terrain = self.walk.terrain
        return 0.0 if terrain is None else float(terrain.height_at(np.array([[x, y]]))[0])

    def _look_at(self) -> np.ndarray:
        return np.append(self._base_xy, LOOK_AT_HEIGHT * self.walk.policy.robot.nominal_base_height_m)

    def _on_connect(self, client: viser.ClientHandle) -> None:
        look_at = self._look_at()
        follow = self._follow[client.client_id] = FollowCamera(CAMERA_OFFSET_M)
        client.camera.position = follow.place(look_at)
        client.camera.look_at = look_at

    # --- controls ----------------------------------------------------------------------------
    def _queue(self, action: Callable[[], None]) -> None:
        self._actions.put(action)

    def _build_controls(self) -> None:
        gui, walk = self.server.gui, self.walk
        policy = walk.policy
        ranges = policy.controller_config().ranges
        turns = ranges.yaw_rate_radps or (0.0, 0.0)
        with gui.add_folder("Command"):
            self.vx = gui.add_slider("forward speed (m/s)", *ranges.vx_mps, 0.01, walk.vel_mps[0])
            self.vy = gui.add_slider("lateral speed (m/s)", *ranges.vy_mps, 0.01, walk.vel_mps[1])
            self.yaw_rate = gui.add_slider("turn rate (rad/s, + left)", *turns, TURN_STEP_RADPS,
                                           walk.yaw_rate_radps, disabled=not ranges.turning)
            gui.add_markdown("keys J and L turn it left and right" if ranges.turning
                             else "this policy was trained without turning")
            self.step_duration = gui.add_slider("step duration (s)", *ranges.step_duration_s, 0.01,
                                                round(walk.step_duration_s, 2))
        for handle in (self.vx, self.vy, self.yaw_rate, self.step_duration):
            handle.on_update(lambda _: self._queue(
                lambda v=(self.vx.value, self.vy.value, self.step_duration.value, self.yaw_rate.value):
                walk.set_command(*v)))
        for key, sign in TURN_KEYS.items():
            turn = gui.add_command(f"turn {'left' if sign > 0 else 'right'}", hotkey=key, disabled=not ranges.turning,
                                   description=f"turn rate {sign * TURN_STEP_RADPS:+g} rad/s")
            turn.on_trigger(lambda _, sign=sign: self._turn(sign))
        with gui.add_folder("Footstep plan"):
            gui.add_markdown("Click on the ground: it walks there, turning to face the goal and back (a footstep "
                             "plan, drawn first). A speed, turn or switch ends the plan."
                             + ("" if ranges.turning else " Trained without turning, it may fall where a plan turns."))
            upload = gui.add_upload_button("Walk a plan file (JSON, docs/plans.md)", mime_type="application/json")
        upload.on_upload(lambda _: self._queue(
            lambda f=upload.value: walk.set_plan(plan_from_upload(f.content, f.name), f.name)))
        self.server.scene.on_click()(self._on_click)
        switches = planner_switches(policy)
        if switches:
            with gui.add_folder("Planner"):
                for name, value in switches.items():
                    box = gui.add_checkbox(name.replace("_", " "), value)
                    box.on_update(lambda event, name=name: self._queue(
                        lambda v=bool(event.target.value): walk.set_planner(**{name: v})))
        with gui.add_folder("Push"):
            max_impulse = policy.robot.max_push_impulse_ns
            start = policy.robot.scale(IMPULSE, 5.0)  # the push experiment's smaller maximum, BRUCE's 5 N s
            self.impulse = gui.add_slider("impulse (N s)", 0.0, round(max_impulse, 1), 0.1, min(start, max_impulse))
            self.direction = gui.add_slider("direction (deg, 0 forward, 90 left)", -180, 180, 5, 90)
            push = gui.add_button("Push")
            push.on_click(lambda _: self._queue(lambda i=self.impulse.value, d=self.direction.value: walk.push(i, d)))
        with gui.add_folder("Simulation"):
            pause = gui.add_button("Pause / run")
            step = gui.add_button("Step")
            reset = gui.add_button("Reset")
            rtf = gui.add_slider("real-time factor", 0.1, 2.0, 0.05, 1.0)
            terrain = gui.add_dropdown("terrain", list(self._terrains), initial_value="flat")
        pause.on_click(lambda _: self._queue(self._toggle_pause))
        step.on_click(lambda _: self._queue(self._step_once))
        reset.on_click(lambda _: self._queue(walk.reset))
        rtf.on_update(lambda _: setattr(self, "real_time_factor", float(rtf.value)))
        terrain.on_update(lambda _: self._queue(lambda choice=self._terrains[terrain.value]: self._set_terrain(choice)))
        self.readout = gui.add_markdown("")

    def _turn(self, sign: int) -> None:
        """A turn key: the slider moves one step, and its update gives the command."""
        lo, hi = self.yaw_rate.min, self.yaw_rate.max
        self.yaw_rate.value = min(max(round(self.yaw_rate.value + sign * TURN_STEP_RADPS, 2), lo), hi)

    def _on_click(self, event) -> None:
        point = ground_point(event.ray_origin, event.ray_direction)
        self._queue(lambda: self._set_goal(point))

    def _set_goal(self, point: tuple[float, float] | None) -> None:
        if point is None:
            raise UsageError("a goal: click on the ground")
        self.walk.set_goal(*point)

    def _toggle_pause(self) -> None:
        self.paused = not self.paused

    def _step_once(self) -> None:
        self.paused, self._single_steps = True, self._single_steps + 1

    def _set_terrain(self, choice: TerrainChoice) -> None:
        self.walk.set_terrain(choice)
        self._ground.remove()
        self._draw_ground()

    def _show_readout(self) -> None:
        r = self.walk.readout(self.measured_rtf)
        error = "-" if r.last_footstep_error_m is None else f"{100 * r.last_footstep_error_m:.1f} cm"
        self.readout.content = (
            f"**t** {r.sim_time_s:.1f} s{' (paused)' if self.paused else ''} · real-time factor "
            f"{r.real_time_factor:.2f}\n\n"
            f"commanded v_x {r.command_mps[0]:+.2f} m/s, v_y {r.command_mps[1]:+.2f} m/s, turn "
            f"{r.yaw_rate_radps:+.2f} rad/s, T_d {r.step_duration_s:.2f} s\n\n"
            + (f"**plan** {r.plan}\n\n" if r.plan else "") +
            f"measured v_x {r.measured_mps[0]:+.2f} m/s, v_y {r.measured_mps[1]:+.2f} m/s (last step)\n\n"
            f"footstep error {error} (last touchdown) · falls {r.falls} · pushes {r.pushes}"
            + (f"\n\n**not applied:** {self.error}" if self.error else ""))

    # --- simulation thread -------------------------------------------------------------------
    def _run(self) -> None:
        dt = self.walk.loop.dt_s
        draw_every = max(1, round(1.0 / (FRAME_HZ * dt)))
        readout_every = max(1, round(1.0 / (READOUT_HZ * dt)))
        steps, next_wall = 0, time.perf_counter()
        window = [(time.perf_counter(), 0.0)]  # (wall, sim) over about the last second, for the measured rate
        self._draw()
        while not self._stop.is_set():
            while not self._actions.empty():
                try:
                    self._actions.get()()
                    self.error = None
                except FootfallError as err:  # a control the policy cannot take: say so, keep walking
                    self.error = str(err)
            if self.paused and not self._single_steps:
                self._show_readout()
                self._stop.wait(0.05)
                next_wall = time.perf_counter()
                continue
            if self._single_steps:
                self._single_steps -= 1
            self.walk.step()
            if self.walk.plan_error:  # a plan that could not start where it was to: shown as a refused control
                self.error, self.walk.plan_error = self.walk.plan_error, None
            steps += 1
            if steps % draw_every == 0 or self.paused:
                self._draw()
            now = time.perf_counter()
            window.append((now, self.walk.sim_time_s))
            while len(window) > 2 and now - window[0][0] > 1.0:
                window.pop(0)
            span = window[-1][0] - window[0][0]
            self.measured_rtf = (window[-1][1] - window[0][1]) / span if span > 0 else 0.0
            if steps % readout_every == 0:
                self._show_readout()
            next_wall += dt / self.real_time_factor  # 0 when unthrottled (inf)
            if next_wall > now:
                self._stop.wait(next_wall - now)
            else:
                next_wall = now  # behind: run as fast as possible, do not try to catch up

    def start(self) -> None:
        self._thread.start()

    def stop(self) -> None:
        self._stop.set()
        if self._thread.is_alive():
            self._thread.join(timeout=5.0)
        with contextlib.redirect_stdout(io.StringIO()):
            self.server.stop()
        self.walk.close()

    @property
    def url(self) -> str:
        return f"http://{self.server.get_host()}:{self.server.get_port()}"


def measure(view: ViewServer, seconds: float) -> dict:
    """The viewer's own loop, drawing the scene, run as fast as it goes for `seconds` of simulated
    walking: simulated seconds per wall second (what a real-time factor of 1 needs: at least 1)."""
    view.real_time_factor = float("inf")
    t0 = time.perf_counter()
    view.start()
    while view.walk.sim_time_s < seconds and view._thread.is_alive():
        time.sleep(0.05)
    wall_s = time.perf_counter() - t0
    sim_s = view.walk.sim_time_s
    view.stop()
    return {"sim_s": sim_s, "wall_s": wall_s, "real_time_factor": sim_s / wall_s}
