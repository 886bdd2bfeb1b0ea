// Calibration of the normal damping constant to a coefficient of restitution.
#pragma once

namespace wetsep {

// The exponents of a normal law in its non-dimensional collision x'' = -x^p - alpha x^q x' (each
// normal law of contact.hpp names its own: Hertz p = 3/2, q = 1/4; linear p = 1, q = 0).
struct NormalExponents {
  double p, q;
};

// Restitution of one normal collision with damping constant alpha, from the non-dimensional
// equation x'' = -x^p - alpha x^q x' (the law's exponents), x(0) = 0,
// x'(0) = 1, integrated by RK4. With `clip` the total force is limited to >= 0 and the contact
// ends when it reaches zero; otherwise when x returns to 0. Independent of impact speed.
double restitution_for_damping(double alpha, NormalExponents law, bool clip);

// The alpha that gives restitution e (0 < e <= 1), by bisection on restitution_for_damping.
double normal_damping_for_restitution(double e, NormalExponents law, bool clip);

// Tsuji's closed form alpha = -sqrt(5) ln e / sqrt(ln^2 e + pi^2) (Hertz, unclipped); the same as
// the LIGGGHTS/LAMMPS Hertz damping. Used for the tangential dashpot.
double tsuji_alpha_closed_form(double e);

}  // namespace wetsep
