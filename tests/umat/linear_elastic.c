/* Isotropic linear elasticity as an Abaqus/Standard UMAT in C, written for mfsoil's tests: the same as
   linear_elastic.f90, with the Fortran calling convention (every argument by reference, the symbol
   umat_, CMNAME's length as a hidden size_t at the end, DDSDDE column-major). A wrong NPROPS ends the
   process with exit(3), as a C UMAT might. */
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>

void umat_(double* stress, double* statev, double* ddsdde, double* sse, double* spd, double* scd, double* rpl,
           double* ddsddt, double* drplde, double* drpldt, double* stran, double* dstran, double* time, double* dtime,
           double* temp, double* dtemp, double* predef, double* dpred, char* cmname, int* ndi, int* nshr, int* ntens,
           int* nstatv, double* props, int* nprops, double* coords, double* drot, double* pnewdt, double* celent,
           double* dfgrd0, double* dfgrd1, int* noel, int* npt, int* layer, int* kspt, int* jstep, int* kinc,
           size_t cmname_length) {
  (void)statev, (void)sse, (void)spd, (void)scd, (void)rpl, (void)ddsddt, (void)drplde, (void)drpldt, (void)stran;
  (void)time, (void)dtime, (void)temp, (void)dtemp, (void)predef, (void)dpred, (void)cmname, (void)nstatv;
  (void)coords, (void)drot, (void)pnewdt, (void)celent, (void)dfgrd0, (void)dfgrd1, (void)noel, (void)npt;
  (void)layer, (void)kspt, (void)jstep, (void)kinc, (void)cmname_length;
  if (*nprops != 2) {
    fprintf(stderr, "linear_elastic.c: NPROPS = %d, expected 2 (E, nu)\n", *nprops);
    exit(3);
  }
  if (*ndi != 3 || *nshr != 3 || *ntens != 6) {
    fprintf(stderr, "linear_elastic.c: needs NDI = NSHR = 3\n");
    exit(3);
  }
  const double E = props[0], nu = props[1];
  const double g = E / (2 * (1 + nu)), lambda = E * nu / ((1 + nu) * (1 - 2 * nu));
  for (int k = 0; k < 36; ++k) ddsdde[k] = 0.0;
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) ddsdde[i + 6 * j] = lambda;
    ddsdde[i + 6 * i] = lambda + 2 * g;
    ddsdde[(i + 3) + 6 * (i + 3)] = g;
  }
  double ds[6] = {0, 0, 0, 0, 0, 0};
  for (int i = 0; i < 6; ++i)
    for (int j = 0; j < 6; ++j) ds[i] += ddsdde[i + 6 * j] * dstran[j];
  for (int i = 0; i < 6; ++i) stress[i] += ds[i];
}
