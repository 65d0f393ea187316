"""The squares of 0..99, computed over all ranks, printed by rank 0.

    PYTHONPATH=build/python mpirun -np 4 /usr/bin/python3 examples/python/squares.py
"""
import wq

squares = wq.map(lambda i: i * i, 100)  # every rank calls it; rank 0 gets the list, the others None
if squares is not None:
    print(sum(squares), squares[:5])
