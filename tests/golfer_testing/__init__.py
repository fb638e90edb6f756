"""Helpers for golfer's tests and benchmarks, not part of the product.

``synthetic`` makes random but valid batches; ``reference_metrics`` is a slow, loop-by-loop
oracle of the motion metrics that the vectorised implementation is checked against. The tests
find this package through pytest's ``pythonpath`` setting; benchmark scripts put ``tests/`` on
``sys.path`` themselves.
"""
