"""The robot for Foxglove's 3D panel: a frame per body and primitives per geom (foxglove-sdk messages).

- `/tf` (`foxglove.FrameTransforms`): every body's frame in `world`, from the state's `base` and
  `joints` by the model's kinematic tree (web_panels/kinematics.py, as the 3D view does);
- `/scene` (`foxglove.SceneUpdate`): one entity per body, frame-locked to that body's frame, with
  a cube, sphere, cylinder or capsule per geom in the model's colours (sent with the model, so a
  panel opened late gets it from the live server's latest message or the recording's start), and
  the course's cones and lines in `world` while a lap runs (twin/courses/).

The live Foxglove server (server/foxglove_live.py) logs them on its channels; the MCAP recorder
(server/recorder.py) writes the same messages, protobuf-encoded with the SDK's schemas, so a
recording opened in Foxglove shows the robot moving in its 3D panel.
"""

from __future__ import annotations

import foxglove.messages as fm

from web_panels.kinematics import HIDDEN, Kinematics, quat_rotate

TF_TOPIC = "/tf"
SCENE_TOPIC = "/scene"
WORLD = "world"
TF_HZ = 30.0  # transforms per simulated second (the state comes at 100 Hz)


def _colour(rgba) -> fm.Color:
    return fm.Color(r=float(rgba[0]), g=float(rgba[1]), b=float(rgba[2]), a=float(rgba[3]))


def _pose(pos, quat_wxyz) -> fm.Pose:
    w, x, y, z = (float(v) for v in quat_wxyz)
    return fm.Pose(position=fm.Vector3(x=float(pos[0]), y=float(pos[1]), z=float(pos[2])),
                   orientation=fm.Quaternion(x=x, y=y, z=z, w=w))


def _stamp(t_s: float) -> fm.Timestamp:
    # Round the whole time to ns first: t = 1.9999999999 (sums of 0.01 s) is 2 s 0 ns, not 1 s 0 ns.
    sec, nsec = divmod(max(int(round(t_s * 1e9)), 0), 1_000_000_000)
    return fm.Timestamp(sec=sec, nsec=nsec)


class RobotFoxglove:
    """The messages for one `koraidon/model`."""

    def __init__(self, model: dict) -> None:
        self.model = model
        self.kin = Kinematics(model)
        self.names = {b["id"]: b["name"] for b in model["bodies"]}
        self._next_tf_t: float | None = None

    def scene(self, t_s: float = 0.0) -> fm.SceneUpdate:
        """One entity per body (frame-locked), its geoms as primitives."""
        by_body: dict[int, dict] = {}
        for g in self.model["geoms"]:
            if g["type"] in ("plane", "mesh") or g["name"] in HIDDEN or g["body"] == 0:
                continue
            prims = by_body.setdefault(g["body"], {"cubes": [], "spheres": [], "cylinders": []})
            size, colour, pose = g["size"], _colour(g["rgba"]), _pose(g["pos"], g["quat_wxyz"])
            if g["type"] == "box":
                prims["cubes"].append(fm.CubePrimitive(pose=pose, size=fm.Vector3(x=2 * size[0], y=2 * size[1], z=2 * size[2]), color=colour))
            elif g["type"] in ("sphere", "ellipsoid"):
                r = size if g["type"] == "ellipsoid" else [size[0]] * 3
                prims["spheres"].append(fm.SpherePrimitive(pose=pose, size=fm.Vector3(x=2 * r[0], y=2 * r[1], z=2 * r[2]), color=colour))
            elif g["type"] in ("cylinder", "capsule"):
                r, h = size[0], size[1]
                prims["cylinders"].append(fm.CylinderPrimitive(pose=pose, size=fm.Vector3(x=2 * r, y=2 * r, z=2 * h),
                                                               bottom_scale=1.0, top_scale=1.0, color=colour))
                if g["type"] == "capsule":  # the two caps, at +-h along the geom's z
                    for sign in (-1.0, 1.0):
                        end = [g["pos"][k] + v for k, v in enumerate(quat_rotate(g["quat_wxyz"], (0.0, 0.0, sign * h)))]
                        prims["spheres"].append(fm.SpherePrimitive(pose=_pose(end, g["quat_wxyz"]),
                                                                   size=fm.Vector3(x=2 * r, y=2 * r, z=2 * r), color=colour))
        entities = [fm.SceneEntity(timestamp=_stamp(t_s), frame_id=self.names[b], id=f"robot/{self.names[b]}", frame_locked=True,
                                   cubes=p["cubes"], spheres=p["spheres"], cylinders=p["cylinders"])
                    for b, p in sorted(by_body.items())]
        return fm.SceneUpdate(entities=entities)

    def transforms(self, state: dict, every: bool = False) -> fm.FrameTransforms | None:
        """Every body's frame in `world` at the state's time; None between TF_HZ samples (unless every)."""
        t = float(state.get("t", 0.0))
        if not every:
            due = self._next_tf_t
            if due is not None and due - 1.0 <= t < due - 1e-9:  # not yet (a reset runs time back: start over)
                return None
            # On a grid of 1/TF_HZ: states at 100 Hz give 30 Hz, not every fourth state's 25 Hz.
            self._next_tf_t = t + 1.0 / TF_HZ if due is None or t >= due + 1.0 / TF_HZ or t < due - 1.0 else due + 1.0 / TF_HZ
        pos, quat = self.kin.body_poses(state)
        stamp = _stamp(t)
        tfs = []
        for b in self.model["bodies"][1:]:
            w, x, y, z = (float(v) for v in quat[b["id"]])
            p = pos[b["id"]]
            tfs.append(fm.FrameTransform(timestamp=stamp, parent_frame_id=WORLD, child_frame_id=b["name"],
                                         translation=fm.Vector3(x=float(p[0]), y=float(p[1]), z=float(p[2])),
                                         rotation=fm.Quaternion(x=x, y=y, z=z, w=w)))
        return fm.FrameTransforms(transforms=tfs)


def course_scene(course, t_s: float = 0.0) -> fm.SceneUpdate:
    """A course in `world`: cones (cones: cylinders with a pointed top), gate and finish lines."""
    cones = [fm.CylinderPrimitive(pose=_pose((c.x_m, c.y_m, 0.25), (1, 0, 0, 0)), size=fm.Vector3(x=2 * c.r_m, y=2 * c.r_m, z=0.5),
                                  bottom_scale=1.0, top_scale=0.0, color=fm.Color(r=1.0, g=0.47, b=0.08, a=1.0))
             for c in course.cones]
    segments = [(g.a, g.b, fm.Color(r=0.16, g=0.43, b=0.9, a=1.0)) for g in course.gates]
    if course.finish is not None:
        segments.append((course.finish.a, course.finish.b, fm.Color(r=0.05, g=0.05, b=0.05, a=1.0)))
    lines = [fm.LinePrimitive(type=fm.LinePrimitiveLineType.LineList, pose=_pose((0, 0, 0.01), (1, 0, 0, 0)), thickness=0.08,
                              scale_invariant=False, points=[fm.Point3(x=a[0], y=a[1], z=0.0), fm.Point3(x=b[0], y=b[1], z=0.0)],
                              color=col)
             for a, b, col in segments]
    return fm.SceneUpdate(entities=[fm.SceneEntity(timestamp=_stamp(t_s), frame_id=WORLD, id="course", cylinders=cones, lines=lines)])


def no_course() -> fm.SceneUpdate:
    return fm.SceneUpdate(deletions=[fm.SceneEntityDeletion(type=fm.SceneEntityDeletionType.MatchingId, id="course")])
