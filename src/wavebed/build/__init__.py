"""From a validated case to the objects that run it: the assembly layer, above the schema
(:mod:`wavebed.config`) and below the runs. The builders read the case's sections.

* :mod:`~wavebed.build.grains`: the box, how grains move, the grain model and its contact law;
* :mod:`~wavebed.build.forcing`: what drives the fluid, and the near-bed free stream;
* :mod:`~wavebed.build.fluid`: each discretisation's fluid, and the coupled model.
"""

from wavebed.build.fluid import coupled_model
from wavebed.build.grains import box, granular_model, motion

__all__ = ["box", "coupled_model", "granular_model", "motion"]
