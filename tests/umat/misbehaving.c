/* UMATs that misbehave, for mfsoil's tests of bad input: linear elasticity (E = 1e5 kPa, nu = 0.25) that,
   as compiled with one of these macros,
     MISBEHAVE_NAN     returns a NaN stress from the 3rd call on;
     MISBEHAVE_NAN_AT  returns a NaN stress at the point NOEL = PROPS(1) on every call with a strain
                       increment other than an isotropic one (a law that refuses one point's states in a
                       step, and so, on several ranks, the states of one rank's points only; SPARC's probe
                       of the stiffness under isotropic compression, on every rank alike, passes);
     MISBEHAVE_PNEWDT  asks for a smaller increment (PNEWDT = 0.5) on every call with a strain increment;
     MISBEHAVE_CRASH   dereferences a null pointer on the 3rd call (SIGSEGV);
     MISBEHAVE_EXIT    rejects NSTATV != 2 with a message and exit(2);
     MISBEHAVE_NO_UMAT exports no umat_ at all (a C function `umat` without the Fortran underscore). */
#include <math.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>

#ifdef MISBEHAVE_NO_UMAT
#define UMAT_SYMBOL umat
#else
#define UMAT_SYMBOL umat_
#endif

static int calls = 0;

void UMAT_SYMBOL(double* stress, double* statev, double* ddsdde, double* sse, double* spd, double* scd, double* rpl,
                 double* ddsddt, double* drplde, double* drpldt, double* stran, double* dstran, double* time,
                 double* dtime, double* temp, double* dtemp, double* predef, double* dpred, char* cmname, int* ndi,
                 int* nshr, int* ntens, int* nstatv, double* props, int* nprops, double* coords, double* drot,
                 double* pnewdt, double* celent, double* dfgrd0, double* dfgrd1, int* noel, int* npt, int* layer,
                 int* kspt, int* jstep, int* kinc, size_t cmname_length) {
  (void)statev, (void)sse, (void)spd, (void)scd, (void)rpl, (void)ddsddt, (void)drplde, (void)drpldt, (void)stran;
  (void)time, (void)dtime, (void)temp, (void)dtemp, (void)predef, (void)dpred, (void)cmname, (void)nstatv;
  (void)coords, (void)drot, (void)pnewdt, (void)celent, (void)dfgrd0, (void)dfgrd1, (void)noel, (void)npt;
  (void)layer, (void)kspt, (void)jstep, (void)kinc, (void)cmname_length, (void)ndi, (void)nshr, (void)ntens;
  (void)props, (void)nprops;
  ++calls;
#ifdef MISBEHAVE_EXIT
  if (*nstatv != 2) {
    fprintf(stderr, "misbehaving.c: NSTATV = %d, expected 2\n", *nstatv);
    exit(2);
  }
#endif
#ifdef MISBEHAVE_CRASH
  if (calls >= 3) *(volatile int*)(size_t)(calls - calls) = 1;
#endif
  const double g = 1e5 / 2.5, lambda = 1e5 * 0.25 / (1.25 * 0.5);
  for (int k = 0; k < 36; ++k) ddsdde[k] = 0.0;
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) ddsdde[i + 6 * j] = lambda;
    ddsdde[i + 6 * i] = lambda + 2 * g;
    ddsdde[(i + 3) + 6 * (i + 3)] = g;
  }
  double size = 0;
  for (int i = 0; i < 6; ++i) {
    double ds = 0;
    for (int j = 0; j < 6; ++j) ds += ddsdde[i + 6 * j] * dstran[j];
    stress[i] += ds;
    size += fabs(dstran[i]);
  }
#ifdef MISBEHAVE_NAN
  if (calls >= 3) stress[0] = NAN;
#endif
#ifdef MISBEHAVE_NAN_AT
  const int isotropic = dstran[0] == dstran[1] && dstran[1] == dstran[2] && dstran[3] == 0 && dstran[4] == 0 && dstran[5] == 0;
  if (size > 0 && !isotropic && *nprops >= 1 && *noel == (int)props[0]) stress[0] = NAN;
#endif
#ifdef MISBEHAVE_PNEWDT
  if (size > 0) *pnewdt = 0.5;
#endif
  (void)size;
}
