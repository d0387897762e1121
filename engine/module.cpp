// anisonav._engine: every compiled kernel of anisonav, built ahead of time.
#include "bindings.hpp"

NB_MODULE(_engine, m) {
    m.doc() = "anisonav's compiled engine (C++20): searches, arc costs, eikonal, refinement, render";
    anisonav::bind_costs(m);
    anisonav::bind_model(m);
    anisonav::bind_exact(m);
    anisonav::bind_astar(m);
    anisonav::bind_eikonal(m);
    anisonav::bind_refine(m);
    anisonav::bind_render(m);
}
