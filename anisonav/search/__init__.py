"""Search: arc costs on the stencil graph and exact shortest-path kernels (paper §3, docs/model.md §3)."""
