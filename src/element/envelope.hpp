// Response envelopes (Gudehus 1979): the stress rates a law answers to stretchings of unit size in all
// directions at one state. In the Rendulic plane of axisymmetric states the directions are
// D(a) = cos a e1 (x) e1 + (sin a / sqrt 2)(e2 (x) e2 + e3 (x) e3), |D| = 1, and the responses
// (sqrt 2 sigma3', sigma1') draw a closed curve: an ellipse for a law of the form L:D + N|D|
// (hypoplasticity without intergranular strain), centred on N.
#pragma once

#include <vector>

#include "element/element_test.hpp"

namespace mfsoil::element {

struct EnvelopePoint {
  double angle;     // a, radians
  Tensor stretching;  // D(a)
  Tensor response;    // T° = H(T, D(a), e, q), kPa per unit strain
};

// directions >= 4 angles a = 2 pi k / directions. An incremental law (a UMAT) answers with its secant
// over a strain increment of 1e-5 in each direction.
std::vector<EnvelopePoint> response_envelope(const Material& m, const ElementState& state, int directions);

}  // namespace mfsoil::element
