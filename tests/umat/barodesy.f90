! Barodesy for sand, 2012 version (Kolymbas 2012), as an Abaqus/Standard UMAT written for mfsoil's tests:
!   T° = h (f R0 + g T0) |D|,  R = tr(D0) I + c1 exp(c2 D0),  f = c4 tr D0 + c5 (e - e_c) + c6,  g = -c6,
!   h = |T|^c3,  e_c = (1 + e_c0) exp(|T|^(1 - c3) / (c4 (1 - c3))) - 1.
! PROPS = (c1, c2, c3, c4, c5, c6, e_c0); STATEV(1) = e. The increment D = DSTRAN / DTIME (engineering
! shears halved) is integrated by classical Runge-Kutta substeps of at most 1e-4 of strain, e with it by
! e' = (1 + e) tr D; DDSDDE is dH/dD at the start of the increment by central differences. Written
! independently of mfsoil's C++ (matrix exponential by scaled Taylor series, no eigen-decomposition), so
! that agreeing with the built-in law checks the UMAT interface, not a shared code path.
module barodesy_2012
  implicit none
  double precision, parameter :: identity(3, 3) = reshape([1d0, 0d0, 0d0, 0d0, 1d0, 0d0, 0d0, 0d0, 1d0], [3, 3])
contains
  function expm(a) result(e)
    double precision, intent(in) :: a(3, 3)
    double precision :: e(3, 3), term(3, 3), s(3, 3)
    integer :: k, squarings
    squarings = max(0, ceiling(log(max(sqrt(sum(a * a)), 1d-300) / 0.25d0) / log(2d0)))
    s = a / 2d0**squarings
    e = identity
    term = identity
    do k = 1, 18
      term = matmul(term, s) / k
      e = e + term
    end do
    do k = 1, squarings
      e = matmul(e, e)
    end do
  end function expm

  function trace(a) result(t)
    double precision, intent(in) :: a(3, 3)
    double precision :: t
    t = a(1, 1) + a(2, 2) + a(3, 3)
  end function trace

  ! H(T, D, e) of barodesy
  function rate(c, t, d, e) result(h)
    double precision, intent(in) :: c(7), t(3, 3), d(3, 3), e
    double precision :: h(3, 3), d0(3, 3), r(3, 3), sigma, dn, ec, f
    sigma = sqrt(sum(t * t))
    dn = sqrt(sum(d * d))
    h = 0
    if (sigma == 0 .or. dn == 0) return
    d0 = d / dn
    r = trace(d0) * identity + c(1) * expm(c(2) * d0)
    ec = (1 + c(7)) * exp(sigma**(1 - c(3)) / (c(4) * (1 - c(3)))) - 1
    f = c(4) * trace(d0) + c(5) * (e - ec) + c(6)
    h = sigma**c(3) * (f * r / sqrt(sum(r * r)) - c(6) * t / sigma) * dn
  end function rate

  function tensor(v, shear) result(a)  ! Voigt 11 22 33 12 13 23 -> 3 x 3; shear: 1 (stress) or 1/2 (strain)
    double precision, intent(in) :: v(6), shear
    double precision :: a(3, 3)
    a = reshape([v(1), shear * v(4), shear * v(5), shear * v(4), v(2), shear * v(6), shear * v(5), shear * v(6), v(3)], &
                [3, 3])
  end function tensor

  function voigt(a) result(v)
    double precision, intent(in) :: a(3, 3)
    double precision :: v(6)
    v = [a(1, 1), a(2, 2), a(3, 3), a(1, 2), a(1, 3), a(2, 3)]
  end function voigt
end module barodesy_2012

subroutine umat(stress, statev, ddsdde, sse, spd, scd, rpl, ddsddt, drplde, drpldt, stran, dstran, time, dtime, &
                temp, dtemp, predef, dpred, cmname, ndi, nshr, ntens, nstatv, props, nprops, coords, drot, pnewdt, &
                celent, dfgrd0, dfgrd1, noel, npt, layer, kspt, jstep, kinc)
  use barodesy_2012
  implicit none
  character(len=80) :: cmname
  integer :: ndi, nshr, ntens, nstatv, nprops, noel, npt, layer, kspt, jstep(4), kinc
  double precision :: stress(ntens), statev(nstatv), ddsdde(ntens, ntens), sse, spd, scd, rpl, ddsddt(ntens), &
                      drplde(ntens), drpldt, stran(ntens), dstran(ntens), time(2), dtime, temp, dtemp, predef(1), &
                      dpred(1), props(nprops), coords(3), drot(3, 3), pnewdt, celent, dfgrd0(3, 3), dfgrd1(3, 3)
  double precision :: t(3, 3), d(3, 3), k1(3, 3), k2(3, 3), k3(3, 3), k4(3, 3), dd(3, 3), probe(3, 3)
  double precision :: e, h, dn, step, unit(6), hp(3, 3), hm(3, 3)
  double precision :: l1, l2, l3, l4
  integer :: n, s, k
  if (nprops /= 7) then
    write (0, '(a, i0, a)') 'barodesy.f90: NPROPS = ', nprops, ', expected 7 (c1 .. c6, e_c0)'
    stop 1
  end if
  if (nstatv < 1) then
    write (0, '(a)') 'barodesy.f90: NSTATV = 0: STATEV(1) must hold the void ratio'
    stop 1
  end if
  if (ndi /= 3 .or. nshr /= 3) stop 'barodesy.f90: needs NDI = NSHR = 3'
  t = tensor(stress, 1d0)
  e = statev(1)
  dd = tensor(dstran, 0.5d0)
  d = 0
  if (dtime > 0) d = dd / dtime
  ! The tangent at the start: dH/dD by central differences (at |D| = 0, where H has none, that of
  ! isotropic compression, as the built-in law returns).
  probe = d
  dn = sqrt(sum(d * d))
  if (dn == 0) probe = -identity / sqrt(3d0)
  step = 1d-6 * sqrt(sum(probe * probe))
  do k = 1, 6
    unit = 0
    unit(k) = 1
    hp = rate(props, t, probe + step * tensor(unit, 0.5d0), e)
    hm = rate(props, t, probe - step * tensor(unit, 0.5d0), e)
    ddsdde(:, k) = voigt(hp - hm) / (2 * step)
  end do
  n = max(1, ceiling(sqrt(sum(dd * dd)) / 1d-4))
  h = dtime / n
  do s = 1, n
    k1 = rate(props, t, d, e)
    l1 = (1 + e) * trace(d)
    k2 = rate(props, t + 0.5d0 * h * k1, d, e + 0.5d0 * h * l1)
    l2 = (1 + e + 0.5d0 * h * l1) * trace(d)
    k3 = rate(props, t + 0.5d0 * h * k2, d, e + 0.5d0 * h * l2)
    l3 = (1 + e + 0.5d0 * h * l2) * trace(d)
    k4 = rate(props, t + h * k3, d, e + h * l3)
    l4 = (1 + e + h * l3) * trace(d)
    t = t + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    e = e + h / 6 * (l1 + 2 * l2 + 2 * l3 + l4)
  end do
  stress = voigt(t)
  statev(1) = e
end subroutine umat
