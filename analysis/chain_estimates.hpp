#pragma once
/// Closed-form force-chain estimates of Wang et al., "Dispersive wave propagation in disordered
/// flexible fibers", to compare with the chains measured by shortest_force_chain().
///
/// theta is the fibers' inclination from the horizontal in radians, in [0, pi/2]; the fiber
/// length is AR d_f. Lengths in m, areas in m^2, volumes in m^3. Every function throws
/// std::invalid_argument, naming the argument, for a non-positive or non-finite input, a
/// packing fraction above 1, or theta outside its range.

namespace fiberdem {

/// Eq. (5): number of fibers along a force chain crossing the bed,
///   N = V_f_total / (A_s d_f AR phi sin(theta)),
/// i.e. the bed height V_f_total / (phi A_s) over one fiber's vertical extent AR d_f sin(theta).
/// V_f_total: total fiber volume; A_s: bed cross-section; d_f: fiber diameter; AR: aspect
/// ratio; phi: packing fraction in (0, 1]; theta in (0, pi/2] (sin(theta) = 0 throws).
double chain_fiber_count(double V_f_total, double A_s, double d_f, double AR, double phi,
                         double theta);

/// The dispersive distance relative to D_c, L_s / D_c = AR d_f cos(theta) / (2 D_c): half a
/// fiber's horizontal extent, over D_c (> 0). theta in [0, pi/2].
double dispersive_distance_ratio(double AR, double d_f, double theta, double D_c);

}  // namespace fiberdem
