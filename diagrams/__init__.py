"""Diagram builders, typed scenarios and the command-line programs."""
