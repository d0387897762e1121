"""Search: arc costs on the stencil graph and exact shortest-path kernels (paper §3, DESIGN §1)."""
