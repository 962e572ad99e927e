// Push constants of the runtime's own kernels (shaders/gpu/). Include "abi.h", not this file.
TN_ABI_BEGIN

struct AddU32Push {
  uint count;
  uint value;
  uint pad0;
  uint pad1;
};
TN_ABI_SIZE(AddU32Push, 16)

TN_ABI_END
