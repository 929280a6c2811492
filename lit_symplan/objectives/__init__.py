"""Generative objectives: conditional flow matching and DDPM, sharing one prior (prior.py).

Each is three functions over a world ``VelocityField``: ``sample_path``, ``loss``, ``sample``
(plus ``prior``), so one LightningModule trains either.
"""
from .ddpm import DDPM
from .flow_matching import FlowMatching
from .prior import DEFAULT_PRIOR_STD, gaussian_prior, pin, straight_line
from .reflow import Reflow

__all__ = ["DEFAULT_PRIOR_STD", "gaussian_prior", "pin", "straight_line", "FlowMatching", "DDPM", "Reflow"]
