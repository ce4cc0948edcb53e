! Isotropic linear elasticity as an Abaqus/Standard UMAT, written for mfsoil's tests: PROPS = (E, nu),
! no state variables. The update is exact for any strain increment, so mfsoil's built-in linear-elastic
! law (whose increment is one Euler step of a linear rate) must agree with it to rounding.
subroutine umat(stress, statev, ddsdde, sse, spd, scd, rpl, ddsddt, drplde, drpldt, stran, dstran, time, dtime, &
                temp, dtemp, predef, dpred, cmname, ndi, nshr, ntens, nstatv, props, nprops, coords, drot, pnewdt, &
                celent, dfgrd0, dfgrd1, noel, npt, layer, kspt, jstep, kinc)
  implicit none
  character(len=80) :: cmname
  integer :: ndi, nshr, ntens, nstatv, nprops, noel, npt, layer, kspt, jstep(4), kinc
  double precision :: stress(ntens), statev(*), ddsdde(ntens, ntens), sse, spd, scd, rpl, ddsddt(ntens), &
                      drplde(ntens), drpldt, stran(ntens), dstran(ntens), time(2), dtime, temp, dtemp, predef(1), &
                      dpred(1), props(nprops), coords(3), drot(3, 3), pnewdt, celent, dfgrd0(3, 3), dfgrd1(3, 3)
  double precision :: lambda, g
  integer :: i, j
  if (nprops /= 2) then
    write (0, '(a, i0, a)') 'linear_elastic.f90: NPROPS = ', nprops, ', expected 2 (E, nu)'
    stop 1
  end if
  if (ndi /= 3 .or. nshr /= 3) stop 'linear_elastic.f90: needs NDI = NSHR = 3'
  g = props(1) / (2 * (1 + props(2)))
  lambda = props(1) * props(2) / ((1 + props(2)) * (1 - 2 * props(2)))
  ddsdde = 0
  do i = 1, 3
    do j = 1, 3
      ddsdde(i, j) = lambda
    end do
    ddsdde(i, i) = lambda + 2 * g
    ddsdde(i + 3, i + 3) = g  ! engineering shear strains: tau = G gamma
  end do
  stress = stress + matmul(ddsdde, dstran)
end subroutine umat
