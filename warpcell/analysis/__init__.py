"""Observables of the paper on numpy fields (periodic boxes throughout)."""
