// mesh_topology.hpp: combinatorial checks of a triangle mesh (closed, manifold, consistently oriented,
// connected, Euler characteristic), used by the procedural body's self-checks and tests.
#pragma once

#include <vector>

namespace skirt::body {

struct MeshTopology {
  int num_vertices = 0;  // vertices referenced by at least one face
  int num_edges = 0;     // undirected edges
  int num_faces = 0;
  int boundary_edges = 0;        // edges in exactly one face
  int nonmanifold_edges = 0;     // edges in three or more faces
  int misoriented_edges = 0;     // two-face edges traversed the same way by both faces
  int nonmanifold_vertices = 0;  // vertices whose incident faces form more than one fan
  int degenerate_faces = 0;      // faces repeating a vertex index
  int components = 0;            // edge-connected face components
  int euler = 0;                 // V - E + F

  // A closed, oriented 2-manifold in one piece (any genus).
  bool closed_manifold() const {
    return boundary_edges == 0 && nonmanifold_edges == 0 && misoriented_edges == 0 && nonmanifold_vertices == 0 &&
           degenerate_faces == 0 && components == 1;
  }
};

MeshTopology analyse_topology(const std::vector<int>& f, int num_vertices);

}  // namespace skirt::body
