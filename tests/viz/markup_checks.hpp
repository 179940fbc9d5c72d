// Checks shared by the viz tests: counting occurrences, and minimal XML well-formedness for
// what the SVG writers emit.
#pragma once

#include <gtest/gtest.h>

#include <cstddef>
#include <string>
#include <vector>

namespace viz_test {

/// How often `what` occurs in `s` (overlapping occurrences count).
inline std::size_t count(const std::string& s, const std::string& what) {
  std::size_t n = 0;
  for (std::size_t at = s.find(what); at != std::string::npos; at = s.find(what, at + 1)) ++n;
  return n;
}

/// Minimal XML well-formedness for what these writers emit: every element opened is closed in
/// order (self-closing ones count as both), one root <svg>, no raw '&' outside entities.
inline void expect_well_formed(const std::string& doc) {
  ASSERT_EQ(doc.rfind("<?xml", 0), 0u);
  std::vector<std::string> stack;
  std::size_t roots = 0;
  for (std::size_t at = doc.find('<', 1); at != std::string::npos; at = doc.find('<', at + 1)) {
    const std::size_t end = doc.find('>', at);
    ASSERT_NE(end, std::string::npos);
    const std::string tag = doc.substr(at + 1, end - at - 1);
    if (tag[0] == '/') {
      ASSERT_FALSE(stack.empty()) << tag;
      EXPECT_EQ(stack.back(), tag.substr(1)) << "closing " << tag;
      stack.pop_back();
    } else if (tag.back() != '/') {
      const std::string name = tag.substr(0, tag.find_first_of(" \n"));
      if (stack.empty()) ++roots;
      stack.push_back(name);
    }
  }
  EXPECT_TRUE(stack.empty());
  EXPECT_EQ(roots, 1u);
  for (std::size_t at = doc.find('&'); at != std::string::npos; at = doc.find('&', at + 1)) {
    const std::string ent = doc.substr(at, 6);
    EXPECT_TRUE(ent.rfind("&amp;", 0) == 0 || ent.rfind("&lt;", 0) == 0 || ent.rfind("&gt;", 0) == 0 ||
                ent.rfind("&quot;", 0) == 0 || ent.rfind("&apos;", 0) == 0)
        << ent;
  }
}

}  // namespace viz_test
