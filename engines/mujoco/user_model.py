"""MuJoCo side of check_model, by role (this module keeps the two names other packages import):

* :mod:`.model_file` reads a user's MJCF/URDF and its geoms;
* :mod:`.isolate` isolates the head and drops it on its own (:func:`isolate_mujoco`);
* :mod:`.equivalent_sphere` the sphere ``--apply`` collides in place of a mesh or box head;
* :mod:`.effective_mass` the mass the head contact sees at touchdown;
* :mod:`.patch` patches an exported contact into the model (:func:`apply_mujoco`);
* :mod:`.whole_model` frees and poses the whole model head first; :mod:`.whole_drop` drops it.
"""
from __future__ import annotations

from hertz_head_drop.engines.mujoco.isolate import isolate_mujoco  # noqa: F401  (compare.sections.whole_body_falls)
from hertz_head_drop.engines.mujoco.patch import apply_mujoco  # noqa: F401  (compare.own_fall, compare.sections)
