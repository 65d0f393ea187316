! The Fortran module wq under MPI (CMakeLists.txt: 1-4 ranks): for every strategy (master_worker
! with several chunk policies), the loop over 1-based and 0-based indices, with default-integer
! and int64 indices and with type(MPI_Comm) and integer communicators, gives rank 0 the serial
! results bit for bit; wq_map with a bind(c) body does too; ierr carries the C API's statuses for
! bad options, bad arguments, calls out of order and a failed range; the report counts every item.
module fortran_api_bodies
  use, intrinsic :: iso_c_binding
  use, intrinsic :: iso_fortran_env, only: int64
  implicit none
contains
  ! Item k's (0-based) result: a pure function of k.
  real(c_double) function value_of(k)
    integer(int64), intent(in) :: k
    value_of = cos(real(k, c_double)) / real(k + 3, c_double)
  end function value_of

  integer(c_int) function body(first, count, results, user) bind(c)
    integer(c_size_t), value :: first, count
    type(c_ptr), value :: results, user
    real(c_double), pointer :: out(:)
    integer(int64) :: k
    call c_f_pointer(results, out, [count])
    do k = 1, int(count, int64)
      out(k) = value_of(int(first, int64) + k - 1)
    end do
    body = 0
    if (c_associated(user)) body = 0
  end function body

  ! Fails every range that holds item 42.
  integer(c_int) function failing_body(first, count, results, user) bind(c)
    integer(c_size_t), value :: first, count
    type(c_ptr), value :: results, user
    failing_body = body(first, count, results, user)
    if (first <= 42 .and. 42 < first + count) failing_body = 5
  end function failing_body
end module fortran_api_bodies

program fortran_api_test
  use, intrinsic :: iso_c_binding
  use, intrinsic :: iso_fortran_env, only: int32, int64, error_unit, output_unit
  use mpi_f08
  use wq
  use fortran_api_bodies
  implicit none

  integer, parameter :: n = 700
  character(len=16), parameter :: strategies(7) = [character(len=16) :: 'static_block', 'static_cyclic', &
                                                   'random', 'work_stealing', 'adaptive', 'master_worker', &
                                                   'master_worker']
  character(len=8), parameter :: chunks(7) = [character(len=8) :: 'awf-c', 'awf-c', 'awf-c', 'awf-c', 'awf-c', &
                                              'fac2', 'af']
  integer :: rank, nranks, provided, s, failures, total, ierr, ranks, r
  type(wq_options) :: options
  type(wq_loop) :: loop
  type(wq_report) :: report
  type(wq_rank_stats) :: stats
  real(c_double), allocatable, target :: out(:), chunk(:)
  integer(int64) :: first, count, i, items
  integer(int32) :: first32, count32
  logical :: more

  call MPI_Init_thread(MPI_THREAD_MULTIPLE, provided)
  call MPI_Comm_rank(MPI_COMM_WORLD, rank)
  call MPI_Comm_size(MPI_COMM_WORLD, nranks)
  failures = 0
  allocate(out(0:n - 1), chunk(n))

  do s = 1, size(strategies)
    call wq_options_create(options)
    call wq_options_set(options, 'strategy', strategies(s))
    call wq_options_set(options, 'chunk', chunks(s))

    ! 1-based int64 indices on type(MPI_Comm).
    out = 0
    call wq_loop_begin(loop, MPI_COMM_WORLD, int(n, int64), options=options, result_bytes=8, output=c_loc(out))
    do while (wq_next(loop, first, count))
      call expect(first >= 1 .and. first + count - 1 <= n, 'a 1-based range inside 1..n')
      do i = first, first + count - 1
        chunk(i - first + 1) = value_of(i - 1)
      end do
      call wq_done(loop, first, count, c_loc(chunk))
    end do
    call wq_loop_finish(loop, report)
    if (rank == 0) then
      call expect(all_serial(), 'the loop''s results are the serial ones ('//trim(strategies(s))//')')
      call wq_report_ranks(report, ranks)
      call expect(ranks == nranks, 'the report has every rank')
      items = 0
      do r = 0, ranks - 1
        call wq_report_rank(report, r, stats)
        items = items + stats%items
      end do
      call expect(items >= n, 'the report counts every item')
    end if
    call wq_report_destroy(report)

    ! 0-based default-integer indices on an integer communicator (use mpi's handle).
    out = 0
    call wq_loop_begin(loop, MPI_COMM_WORLD%MPI_VAL, int(n, int64), options=options, result_bytes=8, &
                       output=c_loc(out), base=0)
    do while (wq_next(loop, first32, count32))
      call expect(first32 >= 0 .and. first32 + count32 <= n, 'a 0-based range inside 0..n-1')
      do i = first32, first32 + count32 - 1
        chunk(i - first32 + 1) = value_of(i)
      end do
      call wq_done(loop, first32, count32, c_loc(chunk))
    end do
    call wq_loop_finish(loop)
    if (rank == 0) call expect(all_serial(), 'the 0-based loop''s results are the serial ones')

    ! The map with a bind(c) body.
    out = 0
    call wq_map(MPI_COMM_WORLD, int(n, int64), body, result_bytes=8, output=c_loc(out), options=options)
    if (rank == 0) call expect(all_serial(), 'the map''s results are the serial ones ('//trim(strategies(s))//')')
    call wq_options_destroy(options)
    if (rank == 0) write (output_unit, '(a)') '  '//trim(strategies(s))//'/'//trim(chunks(s))//': ok'
  end do

  ! ierr: bad options and arguments.
  call wq_options_create(options)
  call wq_options_set(options, 'no-such-option', '1', ierr)
  call expect(ierr == WQ_ERR_UNKNOWN_OPTION, 'an unknown option is WQ_ERR_UNKNOWN_OPTION')
  call expect(index(wq_error_message(), 'no-such-option') > 0, 'the message names the option')
  call wq_options_set(options, 'prefetch', 'many', ierr)
  call expect(ierr == WQ_ERR_BAD_VALUE, 'a bad value is WQ_ERR_BAD_VALUE')
  call expect(wq_status_name(ierr) == 'WQ_ERR_BAD_VALUE', 'wq_status_name')
  call wq_loop_begin(loop, MPI_COMM_WORLD, int(n, int64), base=2, ierr=ierr)
  call expect(ierr == WQ_ERR_ARGUMENT, 'base 2 is WQ_ERR_ARGUMENT')
  call wq_loop_begin(loop, MPI_COMM_NULL, int(n, int64), ierr=ierr)
  call expect(ierr == WQ_ERR_ARGUMENT, 'MPI_COMM_NULL is WQ_ERR_ARGUMENT')
  call wq_loop_finish(loop, ierr=ierr)
  call expect(ierr == WQ_ERR_NULL, 'finishing a loop never begun is WQ_ERR_NULL')
  call wq_options_set(options, 'fingerprint', merge('zero ', 'other', rank == 0))
  if (nranks == 1) call wq_options_set(options, 'coordinator', 'dedicated')
  call wq_map(MPI_COMM_WORLD, int(n, int64), body, result_bytes=8, output=c_loc(out), options=options, ierr=ierr)
  call expect(ierr == WQ_ERR_CONFIG, 'options that differ between ranks are WQ_ERR_CONFIG on every rank')
  call wq_options_set(options, 'fingerprint', '')
  call wq_options_set(options, 'coordinator', 'auto')

  ! Calls out of order, and a failed range without retries.
  call wq_options_set(options, 'strategy', 'static_block')
  call wq_options_set(options, 'reissue', 'off')  ! else others may copy and deliver rank 0's block first
  call wq_loop_begin(loop, MPI_COMM_WORLD, int(n, int64), options=options)
  ! Rank 0 fails its first range; another rank may hear of the abort before its first range comes.
  more = wq_next(loop, first, count, ierr)
  if (rank == 0) then
    call expect(more, 'static_block gives rank 0 a range')
    call expect(.not. wq_next(loop, first, count, ierr) .and. ierr == WQ_ERR_STATE, &
                'wq_next before wq_done is WQ_ERR_STATE')
    call wq_done(loop, first + 1, count, ierr=ierr)
    call expect(ierr == WQ_ERR_ARGUMENT, 'wq_done of another range is WQ_ERR_ARGUMENT')
    call wq_fail(loop, first, count, 'this range is cursed', ierr)
    call expect(ierr == WQ_OK, 'wq_fail of the range given')
  else if (more) then
    call wq_done(loop, first, count, ierr=ierr)
  end if
  do while (wq_next(loop, first, count, ierr))
    call wq_done(loop, first, count, ierr=ierr)
  end do
  call expect(ierr == merge(WQ_ERR_FAILED, WQ_ERR_ABORTED, rank == 0), 'a failed range fails the run on every rank')
  if (rank == 0) call expect(index(wq_error_message(), 'this range is cursed') > 0, 'rank 0 has the range''s message')
  call wq_loop_finish(loop, ierr=ierr)
  call expect(ierr == merge(WQ_ERR_FAILED, WQ_ERR_ABORTED, rank == 0), 'wq_loop_finish returns the run''s status')
  call expect(.not. c_associated(loop%handle), 'wq_loop_finish frees a loop whose run failed')
  call wq_map(MPI_COMM_WORLD, int(n, int64), failing_body, result_bytes=8, output=c_loc(out), options=options, &
              ierr=ierr)
  call expect(ierr == merge(WQ_ERR_FAILED, WQ_ERR_ABORTED, rank == 0), 'a failing bind(c) body fails the map')
  call wq_options_destroy(options)

  deallocate(out, chunk)
  call MPI_Allreduce(failures, total, 1, MPI_INTEGER, MPI_SUM, MPI_COMM_WORLD)
  if (rank == 0) write (output_unit, '(a,i0,a)') 'fortran_api_test: ', total, ' failed checks'
  call MPI_Finalize()
  if (total /= 0) stop 1

contains

  subroutine expect(condition, what)
    logical, intent(in) :: condition
    character(len=*), intent(in) :: what
    if (.not. condition) then
      write (error_unit, '(a,i0,a)') 'rank ', rank, ': FAILED: '//what//' ('//wq_error_message()//')'
      failures = failures + 1
    end if
  end subroutine expect

  logical function all_serial()
    integer(int64) :: k
    all_serial = .true.
    do k = 0, n - 1
      if (transfer(out(k), 0_int64) /= transfer(value_of(k), 0_int64)) all_serial = .false.
    end do
  end function all_serial

end program fortran_api_test
