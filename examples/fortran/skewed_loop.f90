! A loop in DLS4LB's style from Fortran: the program keeps its own loop over items 1..--items and
! asks libwq for each range (wq_next), as DLS_StartChunk/DLS_EndChunk do. Each item spins for a
! skewed time, mean --mean-us microseconds, rising with the item's index as 4 x^3 (the last items
! cost 4 times the mean, the first almost nothing): what a static split handles worst. Each item's
! result (a pure function of its index) goes to rank 0; --check compares them with a serial loop.
! Rank 0 prints the wall time and each rank's items: the figure bench/scripts/fortran_skewed.py reads.
!
!   mpirun -np 2 wq_skewed_loop_f --items 4000 --mean-us 500 --strategy master_worker --chunk fac2
program skewed_loop
  use, intrinsic :: iso_c_binding
  use, intrinsic :: iso_fortran_env, only: int64, error_unit, output_unit
  use mpi_f08
  use wq
  use example_flags
  implicit none

  integer(int64) :: items = 4000, first, count, i
  real(c_double) :: mean_us = 500d0
  integer :: rank, provided, arg, ierr, base, ranks, r
  logical :: check
  character(len=256) :: flag, value
  type(wq_options) :: options
  type(wq_loop) :: loop
  type(wq_report) :: report
  type(wq_rank_stats) :: stats
  real(c_double), allocatable, target :: results(:), chunk(:)
  real(c_double) :: wall_s

  call MPI_Init_thread(threading_level(), provided)
  call MPI_Comm_rank(MPI_COMM_WORLD, rank)
  call wq_options_create(options)
  check = .false.
  base = 1
  arg = 1
  do while (next_flag(arg, ' --items --mean-us --base --check --help ', ' --items --mean-us --base ', options, &
                      rank, flag, value))
    select case (trim(flag))
    case ('--items')
      read (value, *, iostat=ierr) items
      if (ierr /= 0 .or. items < 1) call fail_usage(rank, '--items takes a positive number, not '//trim(value))
    case ('--mean-us')
      read (value, *, iostat=ierr) mean_us
      if (ierr /= 0 .or. mean_us < 0) call fail_usage(rank, '--mean-us takes a number >= 0, not '//trim(value))
    case ('--base')
      read (value, *, iostat=ierr) base
      if (ierr /= 0 .or. (base /= 0 .and. base /= 1)) call fail_usage(rank, '--base takes 0 or 1, not '//trim(value))
    case ('--check')
      check = .true.
    case ('--help')
      if (rank == 0) write (output_unit, '(a)') &
        'wq_skewed_loop_f: a DLS4LB-style loop over a skewed spin workload, with libwq''s Fortran module', &
        '  --items N       items (default 4000)', &
        '  --mean-us US    mean spin per item in microseconds, rising as 4 x^3 (default 500)', &
        '  --base B        the loop''s first index, 1 (default) or 0', &
        '  --check         compare the results with a serial loop on rank 0; exit 1 if they differ', &
        '  --threading L   MPI threading level: multiple (default), serialized, funneled, single', &
        '  --NAME VALUE    any libwq option (wq_options_set): --strategy, --chunk, --retries, ...'
      call MPI_Finalize()
      stop
    end select
  end do

  if (rank == 0) then
    allocate(results(base:base + items - 1))
  else
    allocate(results(1))
  end if
  allocate(chunk(items))
  call wq_loop_begin(loop, MPI_COMM_WORLD, items, options=options, result_bytes=int(c_sizeof(chunk(1))), &
                     output=c_loc(results), base=base, ierr=ierr)
  if (ierr == WQ_OK) then
    do while (wq_next(loop, first, count, ierr))
      do i = first, first + count - 1
        call spin(cost_us(i - base))
        chunk(i - first + 1) = value_of(i - base)
      end do
      call wq_done(loop, first, count, c_loc(chunk), ierr)
      if (ierr /= WQ_OK) exit
    end do
    if (ierr == WQ_OK) then
      call wq_loop_finish(loop, report, ierr)
    else
      call wq_loop_destroy(loop)  ! after a failed run: wq_loop_finish would return the same status
    end if
  end if
  if (ierr /= WQ_OK) then
    if (rank == 0 .or. ierr == WQ_ERR_CONFIG) write (error_unit, '(a)') 'wq_skewed_loop_f: '//wq_error_message()
    call MPI_Finalize()
    if (ierr == WQ_ERR_CONFIG) stop 2
    stop 1
  end if

  if (rank == 0) then
    if (check) then
      do i = 0, items - 1
        if (transfer(results(base + i), 0_int64) /= transfer(value_of(i), 0_int64)) then
          write (error_unit, '(a,i0,a)') 'wq_skewed_loop_f: item ', base + i, ' differs from the serial loop'
          call MPI_Finalize()
          stop 1
        end if
      end do
      write (output_unit, '(a,i0,a)') 'wq_skewed_loop_f: ', items, ' results match the serial loop'
    end if
    call wq_report_wall_s(report, wall_s)
    call wq_report_ranks(report, ranks)
    write (output_unit, '(a,f0.4,a)', advance='no') 'wq_skewed_loop_f: wall_s ', wall_s, ' items per rank'
    do r = 0, ranks - 1
      call wq_report_rank(report, r, stats)
      write (output_unit, '(a,i0)', advance='no') ' ', stats%items
    end do
    write (output_unit, '(a)') ''
  end if
  call wq_report_destroy(report)
  call wq_options_destroy(options)
  deallocate(results, chunk)
  call MPI_Finalize()

contains

  ! Item k's (0-based) spin: mean_us * 4 x^3 at x = (k + 0.5) / items, whose mean over the items is mean_us.
  real(c_double) function cost_us(k)
    integer(int64), intent(in) :: k
    real(c_double) :: x
    x = (real(k, c_double) + 0.5d0) / real(items, c_double)
    cost_us = mean_us * 4d0 * x**3
  end function cost_us

  ! Busy for `us` microseconds of wall time, as a computation would be.
  subroutine spin(us)
    real(c_double), intent(in) :: us
    real(c_double) :: until
    until = MPI_Wtime() + us * 1d-6
    do while (MPI_Wtime() < until)
    end do
  end subroutine spin

  ! Item k's result: a pure function of k.
  real(c_double) function value_of(k)
    integer(int64), intent(in) :: k
    value_of = sin(real(k, c_double)) * sqrt(real(k + 1, c_double))
  end function value_of

end program skewed_loop
