! The command line of the Fortran examples: --NAME VALUE pairs. The example's own flags are handed
! back by name; every other pair goes to wq_options_set, so any libwq option works by the name the
! C API and the path tracer use (--strategy work_stealing, --chunk gss, --retries 1, ...).
module example_flags
  use, intrinsic :: iso_fortran_env, only: error_unit
  use mpi_f08
  use wq
  implicit none
  private
  public :: threading_level, next_flag, fail_usage

contains

  !> The MPI threading level of --threading (multiple unless asked), read before MPI starts.
  integer function threading_level() result(level)
    character(len=64) :: flag, value
    integer :: i
    level = MPI_THREAD_MULTIPLE
    do i = 1, command_argument_count() - 1
      call get_command_argument(i, flag)
      if (flag /= '--threading') cycle
      call get_command_argument(i + 1, value)
      select case (trim(value))
      case ('single')
        level = MPI_THREAD_SINGLE
      case ('funneled')
        level = MPI_THREAD_FUNNELED
      case ('serialized')
        level = MPI_THREAD_SERIALIZED
      end select
    end do
  end function threading_level

  !> Walks the command line from argument `i`: .true. with the next flag of the example's own
  !> (`own`, a blank-separated list such as ' --points --check ') in `flag` and its value, if it
  !> takes one (`valued`); libwq's options go to `options` on the way. Stops the program with
  !> status 2 on a flag without a value or an option libwq refuses.
  logical function next_flag(i, own, valued, options, rank, flag, value) result(found)
    integer, intent(inout) :: i
    character(len=*), intent(in) :: own, valued
    type(wq_options), intent(inout) :: options
    integer, intent(in) :: rank
    character(len=*), intent(out) :: flag, value
    integer :: ierr
    found = .false.
    value = ''
    do while (i <= command_argument_count())
      call get_command_argument(i, flag)
      i = i + 1
      if (index(own, ' '//trim(flag)//' ') > 0 .and. index(valued, ' '//trim(flag)//' ') == 0) then
        found = .true.
        return
      end if
      if (flag(1:2) /= '--' .or. i > command_argument_count()) &
        call fail_usage(rank, "'"//trim(flag)//"' is not a flag with a value (see --help)")
      call get_command_argument(i, value)
      i = i + 1
      if (index(own, ' '//trim(flag)//' ') > 0 .or. trim(flag) == '--threading') then
        found = trim(flag) /= '--threading'
        if (found) return
        cycle
      end if
      call wq_options_set(options, flag(3:), trim(value), ierr)
      if (ierr /= WQ_OK) call fail_usage(rank, wq_error_message())
    end do
  end function next_flag

  !> One sentence on rank 0's stderr, then exit status 2 on every rank.
  subroutine fail_usage(rank, message)
    integer, intent(in) :: rank
    character(len=*), intent(in) :: message
    if (rank == 0) write (error_unit, '(a)') message
    call MPI_Finalize()
    stop 2
  end subroutine fail_usage

end module example_flags
