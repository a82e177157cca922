"""Space-filling-curve ordering and the binary radix tree shared by neighbour search and gravity.

Particles are sorted along a Morton (Z-order) curve; the tree is the compressed binary radix
tree of the sorted keys (Karras 2012, HPG): a node splits at the highest bit in which its
keys differ, i.e. a spatial bisection of an octree cell, with single-child levels skipped.
Every node is a contiguous range of particles, nodes are stored in depth-first order with a
``skip`` index (the node after the subtree), so walks need no stack.
"""
from .morton import morton_order
from .build import Tree, build_tree, update_node_h
from .walk import collect_candidates

__all__ = ["morton_order", "Tree", "build_tree", "update_node_h", "collect_candidates"]
