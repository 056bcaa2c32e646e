"""releq_gym: underactuated mechanical systems on Lie groups as Gymnasium environments."""

__version__ = "0.1.0"
