// A user's program: includes the umbrella header and uses a little of everything.
#include <deepsig/deepsig.hpp>

#include <cstdio>

int main() {
  const char* bvh =
      "HIERARCHY\nROOT Hips\n{\n OFFSET 0 0 0\n CHANNELS 6 Xposition Yposition Zposition "
      "Zrotation Yrotation Xrotation\n End Site\n {\n  OFFSET 0 1 0\n }\n}\n"
      "MOTION\nFrames: 1\nFrame Time: 0.1\n1 2 3 0 0 0\n";
  const deepsig::Clip clip = deepsig::parse_bvh(bvh, "inline.bvh");
  std::printf("deepsig %d: %zu frames, %zu dofs\n", DEEPSIG_VERSION, clip.motion.frames(),
              clip.motion.dofs());
  return clip.motion.frames() == 1 && clip.motion.dofs() == 6 ? 0 : 1;
}
