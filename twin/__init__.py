"""Koraidon digital twin: MuJoCo model, sensor layer, closed loop, service process.

`from twin import Twin` loads MuJoCo; `twin.bus`, `twin.commands` and
`twin.limits` do not, so that the viewer and the API server can use the Zenoh
contract without the simulation.
"""

__all__ = ["Twin"]


def __getattr__(name):
    if name == "Twin":
        from twin.twin import Twin

        return Twin
    raise AttributeError(name)
