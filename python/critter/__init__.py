"""critter: learning an uninterpreted sensorimotor apparatus, after Pierce (1991).

A robot that knows nothing about its senses and motors learns them from a history: which
senses belong together, how each group is laid out, what the motor commands do to the senses,
the primitive actions, and which of them are turns and which travels.

    import critter
    h = critter.simulate("critter", steps=20000, seed=1)
    m = critter.learn(h)
    m.groups, m.sensoria[0].positions, m.sensoria[0].action_space.primitives
    d = critter.diagnose(m, world="critter")

Keywords are the command line's flags, with its defaults; help(critter.learn) lists them.
"""

try:
    import numpy as _numpy  # noqa: F401
except ImportError:  # an interpreter without numpy: use the one the module was built with
    import sys as _sys

    from ._build import NUMPY_PATH as _NUMPY_PATH

    if _NUMPY_PATH:
        _sys.path.append(_NUMPY_PATH)
    import numpy as _numpy  # noqa: F401

from ._critter import (  # noqa: F401
    ActionDiagnosis,
    ActionSpace,
    Box,
    Component,
    Diagnosis,
    History,
    Model,
    Primitive,
    PrimitiveDiagnosis,
    SenseScaling,
    Sensorium,
    StartDiagnosis,
    diagnose,
    import_carmen,
    import_dpslam,
    import_table,
    learn,
    load_model,
    read_history,
    simulate,
    world_names,
    write_history,
)

__all__ = [
    "ActionDiagnosis",
    "ActionSpace",
    "Box",
    "Component",
    "Diagnosis",
    "History",
    "Model",
    "Primitive",
    "PrimitiveDiagnosis",
    "SenseScaling",
    "Sensorium",
    "StartDiagnosis",
    "diagnose",
    "import_carmen",
    "import_dpslam",
    "import_table",
    "learn",
    "load_model",
    "read_history",
    "simulate",
    "world_names",
    "write_history",
]
