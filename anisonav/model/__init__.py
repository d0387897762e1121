"""The model: ground units, their tensors and the neighbourhood stencils (paper §2–3)."""
