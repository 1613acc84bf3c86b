"""The robot's MuJoCo model: MJCF files, the variant loader and Table I."""

from twin.model.loader import MODEL_DIR, SCENE_XML, load_model, load_spec
from twin.model.table1 import TableI, table1

__all__ = ["MODEL_DIR", "SCENE_XML", "load_model", "load_spec", "TableI", "table1"]
