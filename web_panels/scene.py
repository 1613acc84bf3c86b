"""The robot in a viser scene, built from a `koraidon/model` message, posed from `koraidon/state`.

Each body is a frame (`/robot/<body>`), each geom a mesh under its body frame,
so a frame update per body moves everything (19 pose updates per frame).
Collision duplicates of visual geoms are added hidden, so every geom has a node.
"""

from __future__ import annotations

import math

import numpy as np
import trimesh
import viser

from web_panels.kinematics import HIDDEN, Kinematics, quat_rotate

FOOT_GEOMS = {"LF": "lf_foot", "RF": "rf_foot", "LH": "lh_foot", "RH": "rh_foot"}
STANCE_RGB = (40, 190, 90)
SWING_RGB = (245, 150, 30)
TRAIL_POINTS = 100  # 20 s at 5 Hz


def foot_colour(stance: bool) -> tuple[int, int, int]:
    return STANCE_RGB if stance else SWING_RGB


def geom_mesh(g: dict, meshes: dict) -> trimesh.Trimesh | None:
    """A trimesh for a model geom, in the geom's own frame (None for planes)."""
    t, size = g["type"], g["size"]
    if t == "box":
        return trimesh.creation.box(extents=[2 * s for s in size])
    if t == "sphere":
        return trimesh.creation.icosphere(subdivisions=2, radius=size[0])
    if t == "capsule":
        return trimesh.creation.capsule(height=2 * size[1], radius=size[0], count=[12, 12])
    if t == "cylinder":
        return trimesh.creation.cylinder(radius=size[0], height=2 * size[1], sections=24)
    if t == "ellipsoid":
        m = trimesh.creation.icosphere(subdivisions=3, radius=1.0)
        m.apply_scale(size)
        return m
    if t == "mesh" and g.get("mesh") in meshes:
        mesh = meshes[g["mesh"]]
        return trimesh.Trimesh(np.asarray(mesh["vertices"]), np.asarray(mesh["faces"]), process=False)
    return None


def phase_dials_svg(state: dict) -> str:
    """Four dials LF, RF, LH, RH: the hand at the limb phase, green in stance, orange in swing."""
    parts = ['<svg viewBox="0 0 240 78" width="100%" xmlns="http://www.w3.org/2000/svg" font-family="sans-serif">']
    for k, j in enumerate(state["limbs"]):  # the state's order (LF, RF, LH, RH): no copy here
        limb = state["limbs"][j]
        cx, cy, r = 30 + 60 * k, 32, 24
        colour = "rgb(%d,%d,%d)" % foot_colour(limb["stance"])
        a = limb["phase_rad"] % (2 * math.pi)
        x, y = cx + r * math.sin(a), cy - r * math.cos(a)
        parts.append(f'<circle cx="{cx}" cy="{cy}" r="{r}" fill="none" stroke="#888" stroke-width="2"/>')
        # Stance half of the cycle (phase 0..pi) drawn as an arc.
        parts.append(f'<path d="M {cx} {cy - r} A {r} {r} 0 0 1 {cx} {cy + r}" fill="none" stroke="rgb(40,190,90)" stroke-width="4" opacity="0.35"/>')
        parts.append(f'<line x1="{cx}" y1="{cy}" x2="{x:.1f}" y2="{y:.1f}" stroke="{colour}" stroke-width="4" stroke-linecap="round"/>')
        parts.append(f'<text x="{cx}" y="74" text-anchor="middle" font-size="12">{j}</text>')
    parts.append("</svg>")
    return "".join(parts)


class RobotScene:
    """Scene nodes for one model; `update(state)` poses them (call inside `server.atomic()`)."""

    def __init__(self, server: viser.ViserServer, model: dict, root: str = "/robot") -> None:
        self.server = server
        self.root = root
        self.model = model
        self.kin = Kinematics(model)
        scene = server.scene
        self.body_frames = {}
        for b in model["bodies"][1:]:
            self.body_frames[b["id"]] = scene.add_frame(f"{root}/{b['name']}", show_axes=False)
        self.geom_nodes = {}
        for g in model["geoms"]:
            mesh = geom_mesh(g, model.get("meshes", {}))
            name = g["name"] or f"geom{g['id']}"
            rgb = tuple(int(255 * c) for c in g["rgba"][:3])
            parent = f"{root}/{model['bodies'][g['body']]['name']}" if g["body"] != 0 else f"{root}_world"
            if mesh is None:  # the floor plane: drawn as a grid instead
                self.geom_nodes[g["id"]] = scene.add_grid(f"{parent}/{name}", width=200, height=200, cell_size=1.0,
                                                          plane="xy", position=(0.0, 0.0, 0.0))
                continue
            self.geom_nodes[g["id"]] = scene.add_mesh_simple(
                f"{parent}/{name}", vertices=np.asarray(mesh.vertices, dtype=np.float32), faces=np.asarray(mesh.faces, dtype=np.uint32),
                color=rgb, wxyz=tuple(g["quat_wxyz"]), position=tuple(g["pos"]),
                visible=g["name"] not in HIDDEN, flat_shading=False,
            )
        self.foot_nodes = {j: self.geom_nodes[self._geom_id(name)] for j, name in FOOT_GEOMS.items() if self._geom_id(name) is not None}
        self.com_marker = scene.add_cylinder(f"{root}_markers/com", radius=0.06, height=0.01, color=(220, 30, 30), position=(0, 0, 0.006))
        self.support_line = scene.add_line_segments(f"{root}_markers/support", points=np.zeros((1, 2, 3), dtype=np.float32),
                                                    colors=(30, 30, 220), thickness=3.0, thickness_units="screen")
        self.trail: list = []
        self.trail_node = None
        self.posed = None  # the state last drawn (a new scene must be posed even with no new state)
        self._front = self._geom_id("front_tyre")
        self._rear = self._geom_id("rear_tyre")

    def _geom_id(self, name: str) -> int | None:
        for g in self.model["geoms"]:
            if g["name"] == name:
                return g["id"]
        return None

    def update(self, state: dict) -> None:
        """Pose every body, colour the feet by stance, move the CoM marker and support line."""
        bpos, bquat = self.kin.body_poses(state)
        for i, frame in self.body_frames.items():
            frame.position = tuple(bpos[i])
            frame.wxyz = tuple(bquat[i])
        for j, node in self.foot_nodes.items():
            node.color = foot_colour(bool(state["limbs"][j]["stance"]))
        com = self.kin.center_of_mass(state)
        self.com_marker.position = (float(com[0]), float(com[1]), 0.006)
        if self._front is not None and self._rear is not None:
            gpos = []
            for gid in (self._front, self._rear):
                g = self.model["geoms"][gid]
                gpos.append(bpos[g["body"]] + quat_rotate(bquat[g["body"]], np.asarray(g["pos"])))
            seg = np.array([[[gpos[0][0], gpos[0][1], 0.004], [gpos[1][0], gpos[1][1], 0.004]]], dtype=np.float32)
            self.support_line.points = seg

    def add_trail_point(self, state: dict, draw: bool = True) -> None:
        """A fading trail of the path (called at ~5 Hz); draw=False keeps it without showing it."""
        p = state["base"]["pos_m"]
        self.trail.append((p[0], p[1], 0.003))
        self.trail = self.trail[-TRAIL_POINTS:]
        if draw:
            self.draw_trail(self.trail)

    def draw_trail(self, points) -> None:
        """The trail through these (x, y[, z]) points, fading toward the oldest."""
        if len(points) < 2:
            return
        pts = np.array([(p[0], p[1], 0.003) for p in points], dtype=np.float32)
        segs = np.stack([pts[:-1], pts[1:]], axis=1)
        fade = np.linspace(0.15, 1.0, len(segs))[:, None]
        colours = (255 - fade * np.array([[60, 160, 255]]) + 0).clip(0, 255).astype(np.uint8)
        colours = np.repeat(colours[:, None, :], 2, axis=1)
        if self.trail_node is None:
            self.trail_node = self.server.scene.add_line_segments(f"{self.root}_markers/trail", points=segs, colors=colours, thickness=2.5, thickness_units="screen")
        else:
            self.trail_node.points = segs
            self.trail_node.colors = colours

    def remove(self) -> None:
        for node in list(self.geom_nodes.values()) + list(self.body_frames.values()):
            try:
                node.remove()
            except Exception:
                pass
        for node in (self.com_marker, self.support_line, self.trail_node):
            if node is not None:
                try:
                    node.remove()
                except Exception:
                    pass
