"""Arc costs of the stencil graph (engine/costs/): the tables and policies the kernels price arcs with, the arc-slope models, the potential that reduces them."""
