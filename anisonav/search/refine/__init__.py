"""Refinement (engine/refine/): exact segment costs, shortcuts and relaxation, refined paths and their switchbacks."""
