"""Generative objectives: conditional flow matching and DDPM, sharing one prior."""
from .prior import DEFAULT_PRIOR_STD, gaussian_prior, pin, straight_line
from .flow_matching import FlowMatching

__all__ = ["DEFAULT_PRIOR_STD", "gaussian_prior", "pin", "straight_line", "FlowMatching"]
