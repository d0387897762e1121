// Each concern of the engine registers its functions on the module (module.cpp calls them).
#pragma once

#include <nanobind/nanobind.h>

namespace anisonav {

void bind_costs(nanobind::module_& m);    // costs/: whole-map passes over arc-cost inputs
void bind_model(nanobind::module_& m);    // model/: segment traversal, convex envelopes
void bind_exact(nanobind::module_& m);    // exact/: Dijkstra, buckets, label-correcting, accounting
void bind_astar(nanobind::module_& m);    // astar/: coarse bounds, bounded A*, prefetch
void bind_eikonal(nanobind::module_& m);  // eikonal/: the march and its back-tracking
void bind_refine(nanobind::module_& m);   // refine/: segment costs, shortcuts, relaxation
void bind_render(nanobind::module_& m);   // render/: the overlay's rasteriser

}  // namespace anisonav
