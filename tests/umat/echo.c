/* A UMAT that records what it is given, for mfsoil's tests of the argument list: STATEV receives, in
   this order, DSTRAN(6), STRAN(6), TIME(2), DTIME, DROT(9), DFGRD0(9), DFGRD1(9) (column-major as
   Fortran stores them), NOEL, NPT, LAYER, KSPT, JSTEP(4), KINC, NDI, NSHR, NTENS, NSTATV, NPROPS, PROPS(1),
   the PNEWDT it was given, the length of CMNAME and the position of its last non-blank character
   (1-based); 60 values, so NSTATV must be at least 60. STRESS is left as it is, DDSDDE is the identity. */
#include <stddef.h>

void umat_(double* stress, double* statev, double* ddsdde, double* sse, double* spd, double* scd, double* rpl,
           double* ddsddt, double* drplde, double* drpldt, double* stran, double* dstran, double* time, double* dtime,
           double* temp, double* dtemp, double* predef, double* dpred, char* cmname, int* ndi, int* nshr, int* ntens,
           int* nstatv, double* props, int* nprops, double* coords, double* drot, double* pnewdt, double* celent,
           double* dfgrd0, double* dfgrd1, int* noel, int* npt, int* layer, int* kspt, int* jstep, int* kinc,
           size_t cmname_length) {
  (void)stress, (void)sse, (void)spd, (void)scd, (void)rpl, (void)ddsddt, (void)drplde, (void)drpldt, (void)temp;
  (void)dtemp, (void)predef, (void)dpred, (void)coords, (void)celent;
  if (*nstatv < 60) return;
  double* s = statev;
  for (int k = 0; k < 6; ++k) *s++ = dstran[k];
  for (int k = 0; k < 6; ++k) *s++ = stran[k];
  *s++ = time[0];
  *s++ = time[1];
  *s++ = *dtime;
  for (int k = 0; k < 9; ++k) *s++ = drot[k];
  for (int k = 0; k < 9; ++k) *s++ = dfgrd0[k];
  for (int k = 0; k < 9; ++k) *s++ = dfgrd1[k];
  *s++ = *noel;
  *s++ = *npt;
  *s++ = *layer;
  *s++ = *kspt;
  for (int k = 0; k < 4; ++k) *s++ = jstep[k];
  *s++ = *kinc;
  *s++ = *ndi;
  *s++ = *nshr;
  *s++ = *ntens;
  *s++ = *nstatv;
  *s++ = *nprops;
  *s++ = *nprops > 0 ? props[0] : 0.0;
  *s++ = *pnewdt;
  *s++ = (double)cmname_length;
  size_t last = 0;
  for (size_t k = 0; k < cmname_length; ++k)
    if (cmname[k] != ' ') last = k + 1;
  *s++ = (double)last;
  for (int k = 0; k < 36; ++k) ddsdde[k] = k % 7 == 0 ? 1.0 : 0.0;
}
