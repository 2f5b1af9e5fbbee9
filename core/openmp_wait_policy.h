// OpenMP threads that wait passively. libgomp's default (OMP_WAIT_POLICY unset) has a thread
// that finishes its share of a parallel region spin for up to 300 000 iterations before it
// sleeps; the analysis alternates short parallel regions with serial stages, so on a busy
// machine that spinning is a fifth of an ingest's CPU time and takes cores from other requests.
// libgomp reads the variable once, when it is loaded, before main() runs: setting it in main()
// has no effect, hence the re-execution.
#ifndef GALLOP_CORE_OPENMP_WAIT_POLICY_H_
#define GALLOP_CORE_OPENMP_WAIT_POLICY_H_

namespace gallop {

// Call in main() before any thread starts and before anything the re-execution would repeat at
// a cost (gallopd: first; gallop: after parsing, for the commands that analyse). When neither
// OMP_WAIT_POLICY nor GOMP_SPINCOUNT is set, sets OMP_WAIT_POLICY=passive and re-executes the
// running binary (/proc/self/exe) with the same `argv` (null-terminated, as main() receives it), so
// that the process id, arguments and every other variable stay the same. Returns when a variable
// was already set (the caller's choice is kept) or when the re-execution failed (no /proc: the
// process then runs on with libgomp's default policy).
void UsePassiveOpenMpWaitPolicy(char** argv);

}  // namespace gallop

#endif  // GALLOP_CORE_OPENMP_WAIT_POLICY_H_
