"""From RGB-D sequences to floor plans: frame sources, mapping, exports.

Data flows one way: sources -> frame_parser -> mapper -> export / viz.
"""
