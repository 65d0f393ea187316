! The Fortran module wq: libwq's C API (bindings/c/include/wq/wq.h) through iso_c_binding, so that
! a Fortran program needs no C compiler. Handles are derived types; every call takes an optional
! `ierr` last (absent: a failure stops the program with the message on stderr); communicators are
! type(MPI_Comm) from mpi_f08 or integers from `use mpi`.
!
!   use wq
!   type(wq_loop) :: loop
!   integer(int64) :: first, count, i
!   call wq_loop_begin(loop, MPI_COMM_WORLD, n)       ! indices 1..n by default (base=0: 0..n-1)
!   do while (wq_next(loop, first, count))
!     do i = first, first + count - 1
!       call compute(i)
!     end do
!     call wq_done(loop, first, count)
!   end do
!   call wq_loop_finish(loop)
module wq
  use, intrinsic :: iso_c_binding
  use, intrinsic :: iso_fortran_env, only: error_unit, int32, int64
  use mpi_f08, only: MPI_Comm
  implicit none
  private

  ! The status codes of wq.h, with the same values.
  integer, parameter, public :: WQ_OK = 0, WQ_ERR_NULL = 1, WQ_ERR_ARGUMENT = 2, &
                                WQ_ERR_UNKNOWN_OPTION = 3, WQ_ERR_BAD_VALUE = 4, WQ_ERR_CONFIG = 5, &
                                WQ_ERR_FAILED = 6, WQ_ERR_ABORTED = 7, WQ_ERR_STATE = 8, WQ_ERR_MPI = 9, &
                                WQ_ERR_IO = 10, WQ_ERR_INTERNAL = 11

  !> A run's options, set by name with wq_options_set (the path tracer's flag names).
  type, public :: wq_options
    type(c_ptr) :: handle = c_null_ptr
  end type wq_options

  !> A loop in pull style: wq_loop_begin, then wq_next/wq_done for every range, then wq_loop_finish.
  type, public :: wq_loop
    type(c_ptr) :: handle = c_null_ptr
    integer(int64) :: base = 1  !< the index of the first item as wq_next gives it (1 or 0)
  end type wq_loop

  !> What a run measured (complete on rank 0).
  type, public :: wq_report
    type(c_ptr) :: handle = c_null_ptr
  end type wq_report

  !> One rank's share of a run: wq.h's wq_rank_stats, field for field.
  type, public, bind(c) :: wq_rank_stats
    integer(c_int32_t) :: rank, reserved
    integer(c_int64_t) :: items, chunks
    real(c_double) :: busy_s, idle_s, wall_s, cpu_s
    integer(c_int64_t) :: messages, result_bytes, peak_rss_bytes, reissued_items, duplicate_items
  end type wq_rank_stats

  !> A body for wq_map: computes items first..first+count-1 (0-based, as in C) and writes their
  !> results, result_bytes each, to `results` (c_f_pointer it to an array of `count`); returns 0, or
  !> non-zero if it failed (the range is retried elsewhere, or the run fails).
  abstract interface
    integer(c_int) function wq_body(first, count, results, user) bind(c)
      import :: c_int, c_size_t, c_ptr
      integer(c_size_t), value :: first, count
      type(c_ptr), value :: results, user
    end function wq_body
  end interface
  public :: wq_body

  public :: wq_error_message, wq_status_name
  public :: wq_options_create, wq_options_destroy, wq_options_set
  public :: wq_loop_begin, wq_next, wq_done, wq_fail, wq_loop_finish, wq_loop_destroy
  public :: wq_map
  public :: wq_report_destroy, wq_report_ranks, wq_report_rank, wq_report_wall_s

  !> Begins a loop on a type(MPI_Comm) or an integer communicator.
  interface wq_loop_begin
    module procedure loop_begin_f08, loop_begin_int
  end interface wq_loop_begin
  !> The next range as default integers or int64: .true. while there is one.
  interface wq_next
    module procedure next_int64, next_int32
  end interface wq_next
  interface wq_done
    module procedure done_int64, done_int32
  end interface wq_done
  interface wq_fail
    module procedure fail_int64, fail_int32
  end interface wq_fail
  !> Runs a bind(c) body over the items, on a type(MPI_Comm) or an integer communicator.
  interface wq_map
    module procedure map_f08, map_int
  end interface wq_map

  ! The C API.
  interface
    function c_error_message() bind(c, name="wq_error_message") result(text)
      import :: c_ptr
      type(c_ptr) :: text
    end function c_error_message
    function c_status_name(status) bind(c, name="wq_status_name") result(text)
      import :: c_ptr, c_int
      integer(c_int), value :: status
      type(c_ptr) :: text
    end function c_status_name
    integer(c_int) function c_options_create(options) bind(c, name="wq_options_create")
      import :: c_int, c_ptr
      type(c_ptr) :: options
    end function c_options_create
    integer(c_int) function c_options_destroy(options) bind(c, name="wq_options_destroy")
      import :: c_int, c_ptr
      type(c_ptr), value :: options
    end function c_options_destroy
    integer(c_int) function c_options_set(options, name, value) bind(c, name="wq_options_set")
      import :: c_int, c_ptr, c_char
      type(c_ptr), value :: options
      character(kind=c_char), intent(in) :: name(*), value(*)
    end function c_options_set
    integer(c_int) function c_loop_begin(comm, items, result_bytes, output, options, loop) &
        bind(c, name="wq_loop_begin_f")
      import :: c_int, c_size_t, c_ptr
      integer(c_int), value :: comm
      integer(c_size_t), value :: items, result_bytes
      type(c_ptr), value :: output, options
      type(c_ptr) :: loop
    end function c_loop_begin
    integer(c_int) function c_loop_next(loop, first, count) bind(c, name="wq_loop_next")
      import :: c_int, c_size_t, c_ptr
      type(c_ptr), value :: loop
      integer(c_size_t) :: first, count
    end function c_loop_next
    integer(c_int) function c_loop_done(loop, first, count, results) bind(c, name="wq_loop_done")
      import :: c_int, c_size_t, c_ptr
      type(c_ptr), value :: loop
      integer(c_size_t), value :: first, count
      type(c_ptr), value :: results
    end function c_loop_done
    integer(c_int) function c_loop_fail(loop, first, count, message) bind(c, name="wq_loop_fail")
      import :: c_int, c_size_t, c_ptr, c_char
      type(c_ptr), value :: loop
      integer(c_size_t), value :: first, count
      character(kind=c_char), intent(in) :: message(*)
    end function c_loop_fail
    integer(c_int) function c_loop_finish(loop, report) bind(c, name="wq_loop_finish")
      import :: c_int, c_ptr
      type(c_ptr), value :: loop
      type(c_ptr) :: report
    end function c_loop_finish
    integer(c_int) function c_loop_destroy(loop) bind(c, name="wq_loop_destroy")
      import :: c_int, c_ptr
      type(c_ptr), value :: loop
    end function c_loop_destroy
    integer(c_int) function c_map(comm, items, result_bytes, body, user, output, options, report) &
        bind(c, name="wq_map_f")
      import :: c_int, c_size_t, c_ptr, c_funptr
      integer(c_int), value :: comm
      integer(c_size_t), value :: items, result_bytes
      type(c_funptr), value :: body
      type(c_ptr), value :: user, output, options
      type(c_ptr) :: report
    end function c_map
    integer(c_int) function c_report_destroy(report) bind(c, name="wq_report_destroy")
      import :: c_int, c_ptr
      type(c_ptr), value :: report
    end function c_report_destroy
    integer(c_int) function c_report_ranks(report, count) bind(c, name="wq_report_ranks")
      import :: c_int, c_ptr
      type(c_ptr), value :: report
      integer(c_int) :: count
    end function c_report_ranks
    integer(c_int) function c_report_rank(report, index, stats) bind(c, name="wq_report_rank")
      import :: c_int, c_ptr, wq_rank_stats
      type(c_ptr), value :: report
      integer(c_int), value :: index
      type(wq_rank_stats) :: stats
    end function c_report_rank
    integer(c_int) function c_report_wall_s(report, seconds) bind(c, name="wq_report_wall_s")
      import :: c_int, c_ptr, c_double
      type(c_ptr), value :: report
      real(c_double) :: seconds
    end function c_report_wall_s
    pure integer(c_size_t) function c_strlen(text) bind(c, name="strlen")
      import :: c_size_t, c_ptr
      type(c_ptr), value, intent(in) :: text
    end function c_strlen
  end interface

contains

  ! A C string as a Fortran one.
  function from_c(text) result(string)
    type(c_ptr), intent(in) :: text
    character(len=:), allocatable :: string
    character(kind=c_char), pointer :: chars(:)
    integer :: i, n
    n = int(c_strlen(text))
    call c_f_pointer(text, chars, [n])
    allocate(character(len=n) :: string)
    do i = 1, n
      string(i:i) = chars(i)
    end do
  end function from_c

  ! A Fortran string as a NUL-terminated C one (trailing blanks dropped).
  function to_c(string) result(text)
    character(len=*), intent(in) :: string
    character(kind=c_char, len=len_trim(string) + 1) :: text
    text = trim(string)//c_null_char
  end function to_c

  !> The sentence explaining the last failed call on this thread.
  function wq_error_message() result(message)
    character(len=:), allocatable :: message
    message = from_c(c_error_message())
  end function wq_error_message

  !> The name of a status ("WQ_OK", "WQ_ERR_CONFIG", ...).
  function wq_status_name(status) result(name)
    integer, intent(in) :: status
    character(len=:), allocatable :: name
    name = from_c(c_status_name(int(status, c_int)))
  end function wq_status_name

  ! Hands `status` to `ierr` if given; else stops on a failure, with the message (status 2 for
  ! bad input and bad options, as the project's programs exit, 1 for a failed run).
  subroutine check(status, ierr)
    integer(c_int), intent(in) :: status
    integer, intent(out), optional :: ierr
    if (present(ierr)) then
      ierr = int(status)
    else if (status /= WQ_OK) then
      write (error_unit, '(a)') 'wq: '//wq_error_message()
      select case (status)
      case (WQ_ERR_NULL, WQ_ERR_ARGUMENT, WQ_ERR_UNKNOWN_OPTION, WQ_ERR_BAD_VALUE, WQ_ERR_CONFIG)
        error stop 2
      case default
        error stop 1
      end select
    end if
  end subroutine check

  !> Makes options with every default.
  subroutine wq_options_create(options, ierr)
    type(wq_options), intent(out) :: options
    integer, intent(out), optional :: ierr
    call check(c_options_create(options%handle), ierr)
  end subroutine wq_options_create

  !> Frees options.
  subroutine wq_options_destroy(options, ierr)
    type(wq_options), intent(inout) :: options
    integer, intent(out), optional :: ierr
    call check(c_options_destroy(options%handle), ierr)
    options%handle = c_null_ptr
  end subroutine wq_options_destroy

  !> Sets option `name` to `value` (docs/BINDINGS.md, "Option names"): e.g. ("strategy", "work_stealing").
  subroutine wq_options_set(options, name, value, ierr)
    type(wq_options), intent(inout) :: options
    character(len=*), intent(in) :: name, value
    integer, intent(out), optional :: ierr
    call check(c_options_set(options%handle, to_c(name), to_c(value)), ierr)
  end subroutine wq_options_set

  ! The options' handle, or NULL for the defaults.
  type(c_ptr) function options_handle(options)
    type(wq_options), intent(in), optional :: options
    options_handle = c_null_ptr
    if (present(options)) options_handle = options%handle
  end function options_handle

  subroutine loop_begin_int(loop, comm, items, options, result_bytes, output, base, ierr)
    type(wq_loop), intent(inout) :: loop
    integer, intent(in) :: comm
    integer(int64), intent(in) :: items
    type(wq_options), intent(in), optional :: options
    integer, intent(in), optional :: result_bytes
    type(c_ptr), intent(in), optional :: output
    integer, intent(in), optional :: base
    integer, intent(out), optional :: ierr
    integer(c_size_t) :: bytes
    type(c_ptr) :: out
    bytes = 0
    if (present(result_bytes)) bytes = int(result_bytes, c_size_t)
    out = c_null_ptr
    if (present(output)) out = output
    loop%base = 1
    if (present(base)) loop%base = base
    if (loop%base /= 0 .and. loop%base /= 1) then
      loop%handle = c_null_ptr
      if (present(ierr)) then
        ierr = WQ_ERR_ARGUMENT
        return
      end if
      write (error_unit, '(a)') 'wq: wq_loop_begin: base must be 0 or 1'
      error stop 2
    end if
    call check(c_loop_begin(int(comm, c_int), int(items, c_size_t), bytes, out, options_handle(options), &
                            loop%handle), ierr)
  end subroutine loop_begin_int

  !> Begins a loop over `items` items (collective). Indices are 1..items (base=1, the default) or
  !> 0..items-1 (base=0). With result_bytes, wq_done takes each range's results and rank 0's
  !> `output` (c_loc of a contiguous TARGET array of items * result_bytes bytes, alive until
  !> wq_loop_finish) receives them in their slots.
  subroutine loop_begin_f08(loop, comm, items, options, result_bytes, output, base, ierr)
    type(wq_loop), intent(inout) :: loop
    type(MPI_Comm), intent(in) :: comm
    integer(int64), intent(in) :: items
    type(wq_options), intent(in), optional :: options
    integer, intent(in), optional :: result_bytes
    type(c_ptr), intent(in), optional :: output
    integer, intent(in), optional :: base
    integer, intent(out), optional :: ierr
    call loop_begin_int(loop, comm%MPI_VAL, items, options, result_bytes, output, base, ierr)
  end subroutine loop_begin_f08

  !> The next range, first..first+count-1: .true. while there is one, .false. once this rank's
  !> share is over (count 0) or the run failed (then ierr, or the stop, says why). A call out of
  !> order (WQ_ERR_STATE) leaves first and count as they were.
  logical function next_int64(loop, first, count, ierr) result(more)
    type(wq_loop), intent(inout) :: loop
    integer(int64), intent(inout) :: first, count
    integer, intent(out), optional :: ierr
    integer(c_size_t) :: c_first, c_count
    integer(c_int) :: status
    c_first = 0
    c_count = 0
    status = c_loop_next(loop%handle, c_first, c_count)
    more = status == WQ_OK .and. c_count > 0
    if (status == WQ_OK) then
      first = int(c_first, int64) + loop%base
      count = int(c_count, int64)
    end if
    call check(status, ierr)
  end function next_int64

  logical function next_int32(loop, first, count, ierr) result(more)
    type(wq_loop), intent(inout) :: loop
    integer(int32), intent(inout) :: first, count
    integer, intent(out), optional :: ierr
    integer(int64) :: first64, count64
    first64 = first
    count64 = count
    more = next_int64(loop, first64, count64, ierr)
    first = int(first64, int32)
    count = int(count64, int32)
  end function next_int32

  !> Reports the range computed; `results` (c_loc of its count * result_bytes bytes) if the loop has results.
  subroutine done_int64(loop, first, count, results, ierr)
    type(wq_loop), intent(inout) :: loop
    integer(int64), intent(in) :: first, count
    type(c_ptr), intent(in), optional :: results
    integer, intent(out), optional :: ierr
    type(c_ptr) :: bytes
    bytes = c_null_ptr
    if (present(results)) bytes = results
    call check(c_loop_done(loop%handle, int(first - loop%base, c_size_t), int(count, c_size_t), bytes), ierr)
  end subroutine done_int64

  subroutine done_int32(loop, first, count, results, ierr)
    type(wq_loop), intent(inout) :: loop
    integer(int32), intent(in) :: first, count
    type(c_ptr), intent(in), optional :: results
    integer, intent(out), optional :: ierr
    call done_int64(loop, int(first, int64), int(count, int64), results, ierr)
  end subroutine done_int32

  !> Reports the range failed, saying why: retried elsewhere (option "retries"), or the run's error.
  subroutine fail_int64(loop, first, count, message, ierr)
    type(wq_loop), intent(inout) :: loop
    integer(int64), intent(in) :: first, count
    character(len=*), intent(in) :: message
    integer, intent(out), optional :: ierr
    call check(c_loop_fail(loop%handle, int(first - loop%base, c_size_t), int(count, c_size_t), to_c(message)), &
               ierr)
  end subroutine fail_int64

  subroutine fail_int32(loop, first, count, message, ierr)
    type(wq_loop), intent(inout) :: loop
    integer(int32), intent(in) :: first, count
    character(len=*), intent(in) :: message
    integer, intent(out), optional :: ierr
    call fail_int64(loop, int(first, int64), int(count, int64), message, ierr)
  end subroutine fail_int32

  !> Ends the loop (collective) once wq_next returned .false., and gives its report if asked (none
  !> if the run failed). Frees the loop, unless the call came too early (WQ_ERR_STATE: a range is
  !> still out, or wq_next has not said the end), which leaves it as it was.
  subroutine wq_loop_finish(loop, report, ierr)
    type(wq_loop), intent(inout) :: loop
    type(wq_report), intent(out), optional :: report
    integer, intent(out), optional :: ierr
    type(c_ptr) :: made
    integer(c_int) :: status, freed
    made = c_null_ptr
    status = c_loop_finish(loop%handle, made)
    if (status /= WQ_ERR_STATE .and. status /= WQ_ERR_NULL) then
      freed = c_loop_destroy(loop%handle)
      loop%handle = c_null_ptr
    end if
    if (present(report)) then
      report%handle = made
    else if (c_associated(made)) then
      freed = c_report_destroy(made)
    end if
    call check(status, ierr)
  end subroutine wq_loop_finish

  !> Frees a loop; one not finished fails the ranges it would be given, so no rank hangs.
  subroutine wq_loop_destroy(loop, ierr)
    type(wq_loop), intent(inout) :: loop
    integer, intent(out), optional :: ierr
    call check(c_loop_destroy(loop%handle), ierr)
    loop%handle = c_null_ptr
  end subroutine wq_loop_destroy

  subroutine map_int(comm, items, body, result_bytes, output, user, options, report, ierr)
    integer, intent(in) :: comm
    integer(int64), intent(in) :: items
    procedure(wq_body) :: body
    integer, intent(in), optional :: result_bytes
    type(c_ptr), intent(in), optional :: output, user
    type(wq_options), intent(in), optional :: options
    type(wq_report), intent(out), optional :: report
    integer, intent(out), optional :: ierr
    integer(c_size_t) :: bytes
    type(c_ptr) :: out, data, made
    integer(c_int) :: status, freed
    bytes = 0
    if (present(result_bytes)) bytes = int(result_bytes, c_size_t)
    out = c_null_ptr
    if (present(output)) out = output
    data = c_null_ptr
    if (present(user)) data = user
    made = c_null_ptr
    status = c_map(int(comm, c_int), int(items, c_size_t), bytes, c_funloc(body), data, out, &
                   options_handle(options), made)
    if (present(report)) then
      report%handle = made
    else if (c_associated(made)) then
      freed = c_report_destroy(made)
    end if
    call check(status, ierr)
  end subroutine map_int

  !> Runs `body` over items 0..items-1 (collective); rank 0's `output` (c_loc of a contiguous
  !> array of items * result_bytes bytes) receives every result in its slot; `user` is handed to
  !> the body.
  subroutine map_f08(comm, items, body, result_bytes, output, user, options, report, ierr)
    type(MPI_Comm), intent(in) :: comm
    integer(int64), intent(in) :: items
    procedure(wq_body) :: body
    integer, intent(in), optional :: result_bytes
    type(c_ptr), intent(in), optional :: output, user
    type(wq_options), intent(in), optional :: options
    type(wq_report), intent(out), optional :: report
    integer, intent(out), optional :: ierr
    call map_int(comm%MPI_VAL, items, body, result_bytes, output, user, options, report, ierr)
  end subroutine map_f08

  !> Frees a report.
  subroutine wq_report_destroy(report, ierr)
    type(wq_report), intent(inout) :: report
    integer, intent(out), optional :: ierr
    call check(c_report_destroy(report%handle), ierr)
    report%handle = c_null_ptr
  end subroutine wq_report_destroy

  !> The report's entries: every rank on rank 0, 1 elsewhere.
  subroutine wq_report_ranks(report, count, ierr)
    type(wq_report), intent(in) :: report
    integer, intent(out) :: count
    integer, intent(out), optional :: ierr
    integer(c_int) :: n
    n = 0
    call check(c_report_ranks(report%handle, n), ierr)
    count = int(n)
  end subroutine wq_report_ranks

  !> Entry `index` (0-based: on rank 0 the rank itself).
  subroutine wq_report_rank(report, index, stats, ierr)
    type(wq_report), intent(in) :: report
    integer, intent(in) :: index
    type(wq_rank_stats), intent(out) :: stats
    integer, intent(out), optional :: ierr
    call check(c_report_rank(report%handle, int(index, c_int), stats), ierr)
  end subroutine wq_report_rank

  !> The run's wall time in seconds.
  subroutine wq_report_wall_s(report, seconds, ierr)
    type(wq_report), intent(in) :: report
    real(c_double), intent(out) :: seconds
    integer, intent(out), optional :: ierr
    call check(c_report_wall_s(report%handle, seconds), ierr)
  end subroutine wq_report_wall_s

end module wq
