// The long lab runs' settings under the sanitizers. Built with AddressSanitizer and
// UndefinedBehaviorSanitizer (MFSOIL_SANITIZE, tests/CMakeLists.txt) a run takes 20 to 30 times longer,
// so there such a test runs a coarser variant of itself: fewer points, fewer or larger steps, a shorter
// program, but every assertion of the plain build, so that the code they exercise is still checked for
// memory and undefined-behaviour errors. Where a bound must differ for the coarser variant it stands
// beside the plain one, with the figure measured at the coarser settings.
#pragma once

namespace mfsoil::test {

#ifdef MFSOIL_SANITIZE
inline constexpr bool kSanitize = true;
#else
inline constexpr bool kSanitize = false;
#endif

// `plain` in the plain build, `sanitize` in the build with the sanitizers.
template <class T>
constexpr T plain_or_sanitize(T plain, T sanitize) {
  return kSanitize ? sanitize : plain;
}

}  // namespace mfsoil::test
