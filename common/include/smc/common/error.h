// Errors raised at the toolkit's boundary (files, command line, public API).
#pragma once

#include <stdexcept>
#include <string>

namespace smc {

// Bad input from a user-supplied file or argument. what() reads
// "<source>:<line>: <field>: <reason>" (line and field are omitted when unknown), so the user
// can go straight to the offending place.
class InputError : public std::runtime_error {
 public:
  InputError(std::string source, int line, std::string field, const std::string& reason);
  InputError(std::string source, std::string field, const std::string& reason)
      : InputError(std::move(source), 0, std::move(field), reason) {}

  const std::string& source() const { return source_; }  // file name or "--option"
  int line() const { return line_; }                     // 1-based, 0 when unknown
  const std::string& field() const { return field_; }    // field or column, may be empty

 private:
  std::string source_;
  int line_;
  std::string field_;
};

// A value from a file as a message quotes it: 'text', cut to 40 characters with its length
// ("'1234...' (100000 characters)"), so that a huge cell does not make a huge message.
inline std::string quoted(const std::string& text) {
  constexpr size_t kMax = 40;
  std::string out(1, '\'');
  if (text.size() <= kMax) {
    out.append(text);
    out.push_back('\'');
    return out;
  }
  out.append(text, 0, kMax);
  out.append("...' (");
  out.append(std::to_string(text.size()));
  out.append(" characters)");
  return out;
}

}  // namespace smc
