! A Fortran program built against an installed libwq: the squares of 1..1000 through the module
! wq's loop on the ranks of MPI_COMM_WORLD; rank 0 prints their sum and checks it (333833500).
program consumer
  use, intrinsic :: iso_c_binding
  use, intrinsic :: iso_fortran_env, only: int64
  use mpi_f08
  use wq
  implicit none
  type(wq_loop) :: loop
  integer(int64) :: first, count, i
  integer(c_int64_t), target :: squares(1000), chunk(1000)
  integer :: rank, nranks, provided

  call MPI_Init_thread(MPI_THREAD_MULTIPLE, provided)
  call MPI_Comm_rank(MPI_COMM_WORLD, rank)
  call MPI_Comm_size(MPI_COMM_WORLD, nranks)
  call wq_loop_begin(loop, MPI_COMM_WORLD, 1000_int64, result_bytes=8, output=c_loc(squares))
  do while (wq_next(loop, first, count))
    do i = first, first + count - 1
      chunk(i - first + 1) = i * i
    end do
    call wq_done(loop, first, count, c_loc(chunk))
  end do
  call wq_loop_finish(loop)
  if (rank == 0) then
    print '(a,i0,a,i0)', 'fortran: ranks ', nranks, ' sum ', sum(squares)
    if (sum(squares) /= 333833500_int64) error stop 1
  end if
  call MPI_Finalize()
end program consumer
