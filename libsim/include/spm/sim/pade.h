#pragma once
// Pade approximation of a delay e^{-s tau}: the poles of the [n/n] approximant (its zeros are
// their mirror images), for building a delay into a rational continuous model.
#include "spm/sim/state_space.h"

namespace spm::sim {

/// Roots of the [n/n] Pade approximant of e^{-s tau}: denominator sum_k c_k (s tau)^k with
/// c_k = (2n - k)! n! / ((2n)! k! (n - k)!), numerator the same with (-s tau); its roots are the
/// eigenvalues of the companion matrix (degree <= 10). Returns the n poles (left half plane);
/// the zeros are their mirror images -p. Throws InputError (tau <= 0, n outside 1..10).
ComplexVector PadePoles(double tau_s, int order);

}  // namespace spm::sim
