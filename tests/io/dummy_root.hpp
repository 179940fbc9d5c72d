// Test helper: a BVH text with its hierarchy wrapped in a motionless dummy root, as on the
// Bandai-Namco rig (joint_Root, six zero channels, above Hips). Used by the features and
// repair tests, which check that the layout's root, not skeleton joint 0, is the root.
#pragma once

#include <stdexcept>
#include <string>

namespace deepsig_test {

// `text` is a BVH file as write_bvh writes it (one "ROOT", "MOTION\n", a "Frame Time:" line,
// then one line per frame). Throws std::invalid_argument if it is not.
inline std::string with_dummy_root(const std::string& text) {
  const std::size_t root = text.find("ROOT ");
  const std::size_t motion = text.find("MOTION\n");
  const std::size_t frames_at = motion == std::string::npos ? motion : text.find("Frame Time:", motion);
  if (root == std::string::npos || frames_at == std::string::npos || root > motion) {
    throw std::invalid_argument("with_dummy_root: not a BVH text with ROOT, MOTION and Frame Time");
  }
  std::string wrapped = text.substr(0, root);
  wrapped.append("ROOT joint_Root\n{\nOFFSET 0 0 0\nCHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\nJOINT ");
  wrapped.append(text, root + 5, motion - root - 5);
  wrapped.append("}\n");
  const std::size_t first_line = text.find('\n', frames_at) + 1;
  wrapped.append(text, motion, first_line - motion);
  for (std::size_t at = first_line; at < text.size();) {
    std::size_t end = text.find('\n', at);
    if (end == std::string::npos) end = text.size() - 1;
    wrapped.append("0 0 0 0 0 0 ");
    wrapped.append(text, at, end - at + 1);
    at = end + 1;
  }
  return wrapped;
}

}  // namespace deepsig_test
