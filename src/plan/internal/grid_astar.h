// Stage 1 of the hierarchical planner (internal): A* on a grid of cell costs, 8- or 4-connected,
// with an indexed binary heap sized once per search (no allocation in the inner loop) and the
// admissible octile (or Manhattan) heuristic scaled by the smallest cell cost. Edge cost between
// neighbours a and b: length * (cost[a] + cost[b]) / 2, length 1 or sqrt(2) cells (the model of
// scikit-image's MCP_Geometric, which the tests hold it to).
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "terranav/core/image.h"
#include "terranav/plan/planner.h"

namespace terranav::plan::internal {

struct GridPathResult {
  bool success = false;
  double cost = 0;                     // in cell lengths * cost
  std::vector<Eigen::Vector2i> cells;  // start to goal (col, row)
  size_t expanded = 0;
};

// A reusable search: buffers are sized in the constructor (or on a larger grid) and reused.
class GridAStar {
 public:
  // cost: per cell, finite > 0 where passable; blocked: 1 impassable (the cost is then ignored).
  GridPathResult Search(ImageView<const float> cost, ImageView<const uint8_t> blocked,
                        Eigen::Vector2i start, Eigen::Vector2i goal, Connectivity connectivity);

 private:
  void HeapPush(uint32_t node);
  void HeapDecrease(uint32_t node);
  uint32_t HeapPop();
  void SiftUp(uint32_t pos);
  void SiftDown(uint32_t pos);

  std::vector<double> g_, f_;
  std::vector<uint32_t> parent_;
  std::vector<uint32_t> heap_;      // node ids, min-heap on f_
  std::vector<uint32_t> heap_pos_;  // position of a node in heap_, kNotInHeap, or kClosed
  uint32_t heap_size_ = 0;
};

}  // namespace terranav::plan::internal
