! A parameter sweep from Fortran with libwq's map: for each of --points parameters a, the integral
! of exp(-a x) cos(a x) over [0, 1] by the composite Simpson rule, with more panels for larger a
! (so the items cost from 1 to 64 times as much). The body is a bind(c) function that computes a
! range of items into rank 0's array; --check recomputes every integral serially on rank 0 and
! compares the bits.
!
!   mpirun -np 4 wq_quadrature_f --points 20000 --strategy master_worker --chunk fac2 --check
! The sweep: the integral of each item, and the bind(c) body that computes a range of them.
module quadrature_sweep
  use, intrinsic :: iso_c_binding
  use, intrinsic :: iso_fortran_env, only: int64
  implicit none
  integer(int64) :: points = 10000  !< the items, set from --points

contains

  ! The integral for item `item` (0-based): parameter a from 0.5 to 64.5, 2 * ceiling(a) panels of Simpson.
  real(c_double) function integral(item)
    integer(int64), intent(in) :: item
    real(c_double) :: a, h, x, s
    integer :: panels, k
    a = 0.5d0 + 64d0 * real(item, c_double) / real(points, c_double)
    panels = 64 * ceiling(a)
    h = 1d0 / panels
    s = f(0d0) + f(1d0)
    do k = 1, panels - 1
      x = k * h
      if (mod(k, 2) == 1) then
        s = s + 4d0 * f(x)
      else
        s = s + 2d0 * f(x)
      end if
    end do
    integral = s * h / 3d0
  contains
    real(c_double) function f(t)
      real(c_double), intent(in) :: t
      f = exp(-a * t) * cos(a * t)
    end function f
  end function integral

  ! The body: items first..first+count-1 (0-based) into `results`.
  integer(c_int) function integrate_range(first, count, results, user) bind(c)
    integer(c_size_t), value :: first, count
    type(c_ptr), value :: results, user
    real(c_double), pointer :: out(:)
    integer(int64) :: k
    call c_f_pointer(results, out, [count])
    do k = 1, int(count, int64)
      out(k) = integral(int(first, int64) + k - 1)
    end do
    if (c_associated(user)) continue
    integrate_range = 0
  end function integrate_range

  logical function same_bits(a, b)
    real(c_double), intent(in) :: a, b
    same_bits = transfer(a, 0_int64) == transfer(b, 0_int64)
  end function same_bits

end module quadrature_sweep

program quadrature
  use, intrinsic :: iso_c_binding
  use, intrinsic :: iso_fortran_env, only: int64, error_unit, output_unit
  use mpi_f08
  use wq
  use example_flags
  use quadrature_sweep
  implicit none

  integer :: rank, provided, i, ierr
  logical :: check, differs
  character(len=256) :: flag, value
  type(wq_options) :: options
  type(wq_report) :: report
  real(c_double), allocatable, target :: integrals(:)
  real(c_double) :: wall_s
  integer(int64) :: p

  call MPI_Init_thread(threading_level(), provided)
  call MPI_Comm_rank(MPI_COMM_WORLD, rank)
  call wq_options_create(options)
  check = .false.
  i = 1
  do while (next_flag(i, ' --points --check --help ', ' --points ', options, rank, flag, value))
    select case (trim(flag))
    case ('--points')
      read (value, *, iostat=ierr) points
      if (ierr /= 0 .or. points < 1) call fail_usage(rank, '--points takes a positive number, not '//trim(value))
    case ('--check')
      check = .true.
    case ('--help')
      if (rank == 0) write (output_unit, '(a)') &
        'wq_quadrature_f: a quadrature sweep over MPI with libwq''s Fortran module', &
        '  --points N      parameters to integrate for (default 10000)', &
        '  --check         compare with a serial computation on rank 0; exit 1 if they differ', &
        '  --threading L   MPI threading level: multiple (default), serialized, funneled, single', &
        '  --NAME VALUE    any libwq option (wq_options_set): --strategy, --chunk, --retries, ...'
      call MPI_Finalize()
      stop
    end select
  end do

  if (rank == 0) then
    allocate(integrals(points))
  else
    allocate(integrals(1))
  end if
  call wq_map(MPI_COMM_WORLD, points, integrate_range, result_bytes=int(c_sizeof(integrals(1))), &
              output=c_loc(integrals), options=options, report=report, ierr=ierr)
  if (ierr /= WQ_OK) then
    if (rank == 0 .or. ierr == WQ_ERR_CONFIG) write (error_unit, '(a)') 'wq_quadrature_f: '//wq_error_message()
    call MPI_Finalize()
    if (ierr == WQ_ERR_CONFIG) stop 2
    stop 1
  end if
  call wq_report_wall_s(report, wall_s)
  call wq_report_destroy(report)
  call wq_options_destroy(options)

  if (rank == 0) then
    if (check) then
      differs = .false.
      do p = 1, points
        if (.not. same_bits(integrals(p), integral(p - 1))) then
          write (error_unit, '(a,i0,a)') 'wq_quadrature_f: point ', p, ' differs from the serial computation'
          differs = .true.
          exit
        end if
      end do
      if (differs) then
        call MPI_Finalize()
        stop 1
      end if
      write (output_unit, '(a,i0,a)') 'wq_quadrature_f: ', points, ' integrals match the serial computation'
    end if
    write (output_unit, '(a,es24.16,a,f0.3,a)') 'wq_quadrature_f: sum ', sum(integrals), ' in ', wall_s, ' s'
  end if
  deallocate(integrals)
  call MPI_Finalize()

end program quadrature
