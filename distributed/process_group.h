// The collectives data-parallel work needs, behind one interface: the Gloo backend
// (gloo_process_group.h, c10d's ProcessGroupGloo over a TCPStore) implements it on CPU; a build with
// c10d's ProcessGroupNCCL would implement the same three calls and change nothing above them.
//
// Every call is collective: all ranks make the same calls in the same order. A rank that died or
// never arrived makes the others' call throw a DistributedError (after WorldInfo::timeout at most),
// never hang.
#pragma once

#include <ATen/core/Tensor.h>

#include <memory>
#include <string>
#include <vector>

#include "common/error.h"
#include "distributed/world.h"

namespace motif::distributed {

// A collective failed: a peer is gone, did not arrive in time, or disagrees.
class DistributedError : public Error {
 public:
  using Error::Error;
};

class ProcessGroup {
 public:
  virtual ~ProcessGroup() = default;
  virtual int rank() const = 0;
  virtual int size() const = 0;
  // In place: every tensor becomes the element-wise sum over the ranks (fp32, contiguous).
  virtual void all_reduce_sum(std::vector<at::Tensor>& tensors) = 0;
  // Every rank's `value` under `key` (a name unique to this exchange), in rank order.
  virtual std::vector<std::string> all_gather_bytes(const std::string& key, const std::string& value) = 0;
  // Returns once every rank has called it.
  virtual void barrier() = 0;
};

// Connects this process to its world (blocks until every rank has arrived or the timeout passed).
std::unique_ptr<ProcessGroup> connect(const WorldInfo& world);

// The world of torchrun's variables (world_from_env), connected; nullptr for one process.
std::unique_ptr<ProcessGroup> join_world();

}  // namespace motif::distributed
