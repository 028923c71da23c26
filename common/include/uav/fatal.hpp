// How a program of this project ends when it fails: it says why. Every executable's main() runs
// its body through guarded_main(), so an exception that reaches the top is reported with its
// message ("PROGRAM: error: WHAT", exit status 1), and an exception that ends a thread (which
// the C++ runtime turns into std::terminate, an abort with at most the exception's type and a
// core) is reported the same way before the process ends with status 1.
#pragma once

#include <exception>
#include <functional>
#include <string>

namespace uav::fatal {

// What an exception says: its what(), or that it is not a std::exception.
std::string describe(const std::exception_ptr& e);

// From now on std::terminate (an exception leaving a thread, a noexcept function throwing)
// prints "PROGRAM: error: ..." on stderr and ends the process with status 1. The last call names
// the program.
void report_terminate(const std::string& program);

// report_terminate(program), then body(); an exception leaving body is printed as
// "PROGRAM: error: WHAT" and gives status 1.
int guarded_main(const std::string& program, const std::function<int()>& body);

// The basename of argv[0] (or `fallback` without one), for the messages above.
std::string program_of(int argc, char** argv, const char* fallback);

}  // namespace uav::fatal
