"""evopt: battery capacity, motor power and payload sizing for battery-electric vehicles."""

from .cycles import Cycle, load_cycle_file, load_shipped, shipped_cycles
from .errors import InputError
from .model import Simulation, Simulator, simulate
from .problem import Problem, load_problem

__all__ = [
    "Cycle", "InputError", "Problem", "Simulation", "Simulator", "load_cycle_file",
    "load_problem", "load_shipped", "shipped_cycles", "simulate",
]
