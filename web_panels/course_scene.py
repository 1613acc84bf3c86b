"""A course on the ground of the viser scene: cones, gate lines, the finish and start, kerbs and the
stop box (twin/courses/). Drawn when a lap starts (`koraidon/course`), removed when it ends."""

from __future__ import annotations

import numpy as np
import trimesh
import viser

from twin.courses import Course

CONE_HEIGHT_M = 0.5
CONE_RGB = (255, 120, 20)
GATE_RGB = (40, 110, 230)
GATE_PASSED_RGB = (40, 190, 90)
FINISH_RGB = (20, 20, 20)
START_RGB = (40, 190, 90)
KERB_RGB = (120, 120, 120)
BOX_RGB = (230, 190, 20)
LIFT_M = 0.006  # above the floor grid
START_LINE_HALF_M = 2.0  # the start line drawn across the reset pose, either side of the robot


def _segments(pairs) -> np.ndarray:
    return np.array([[[a[0], a[1], LIFT_M], [b[0], b[1], LIFT_M]] for a, b in pairs], dtype=np.float32)


def _rectangle(box) -> list:
    c = [(box.x_min_m, box.y_min_m), (box.x_max_m, box.y_min_m), (box.x_max_m, box.y_max_m), (box.x_min_m, box.y_max_m)]
    return [(c[i], c[(i + 1) % 4]) for i in range(4)]


class CourseScene:
    """The nodes of one course under `root`; `mark_passed` colours the gates already passed."""

    def __init__(self, server: viser.ViserServer, course: Course, root: str) -> None:
        self.server, self.course, self.root = server, course, root
        scene = server.scene
        self.nodes: list = []
        cone = trimesh.creation.cone(radius=1.0, height=CONE_HEIGHT_M, sections=24)
        for i, c in enumerate(course.cones):
            mesh = cone.copy()
            mesh.apply_scale((c.r_m, c.r_m, 1.0))
            self.nodes.append(scene.add_mesh_simple(f"{root}/cone{i}", vertices=mesh.vertices.astype(np.float32),
                                                    faces=mesh.faces.astype(np.uint32), color=CONE_RGB,
                                                    position=(c.x_m, c.y_m, 0.0)))
        self.gate_nodes = []
        for i, g in enumerate(course.gates):
            node = scene.add_line_segments(f"{root}/gate{i}", points=_segments([(g.a, g.b)]), colors=GATE_RGB,
                                           thickness=4.0, thickness_units="screen")
            self.gate_nodes.append(node)
            mid = (0.5 * (g.a[0] + g.b[0]), 0.5 * (g.a[1] + g.b[1]), 0.3)
            self.nodes.append(scene.add_label(f"{root}/gate{i}_label", text=f"{i + 1}", position=mid, anchor="center-center"))
        self.nodes += self.gate_nodes
        if course.finish is not None:
            f = course.finish
            self.nodes.append(scene.add_line_segments(f"{root}/finish", points=_segments([(f.a, f.b)]), colors=FINISH_RGB,
                                                      thickness=6.0, thickness_units="screen"))
        # The start line: across the robot's reset pose (the origin, facing +x).
        self.nodes.append(scene.add_line_segments(f"{root}/start", points=_segments([((0.0, -START_LINE_HALF_M), (0.0, START_LINE_HALF_M))]),
                                                  colors=START_RGB, thickness=6.0, thickness_units="screen"))
        if course.bounds is not None:
            b = course.bounds
            kerbs = [((b.x_min_m, b.y_min_m), (b.x_max_m, b.y_min_m)), ((b.x_min_m, b.y_max_m), (b.x_max_m, b.y_max_m))]
            self.nodes.append(scene.add_line_segments(f"{root}/kerbs", points=_segments(kerbs), colors=KERB_RGB, thickness=5.0, thickness_units="screen"))
        if course.stop_box is not None:
            self.nodes.append(scene.add_line_segments(f"{root}/stop_box", points=_segments(_rectangle(course.stop_box)),
                                                      colors=BOX_RGB, thickness=5.0, thickness_units="screen"))
        self.passed = -1

    def mark_passed(self, gates_passed: int) -> None:
        if gates_passed == self.passed:
            return
        self.passed = gates_passed
        for i, node in enumerate(self.gate_nodes):
            rgb = GATE_PASSED_RGB if i < gates_passed else GATE_RGB
            node.colors = np.tile(np.array(rgb, dtype=np.uint8), (1, 2, 1))  # one segment, two ends

    def remove(self) -> None:
        for node in self.nodes:
            try:
                node.remove()
            except Exception:
                pass
