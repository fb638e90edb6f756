"""Whole-pipeline runs that chain every stage: the end-to-end demo and its report."""
