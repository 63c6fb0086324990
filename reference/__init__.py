"""Benchmark inputs, published results and bundled cases, one folder per source (installed as package data)."""
from pathlib import Path

REFERENCE_DIR = Path(__file__).resolve().parent
