#include "pebbledem/core/process.h"

#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

#include <fmt/format.h>

#include "pebbledem/core/error.h"

extern char** environ;

namespace pebbledem {

int RunProgram(const ProgramRun& run) {
  if (run.arguments.empty()) throw Error("RunProgram: no program given");
  std::vector<std::string> args = run.arguments;
  std::vector<char*> argv;
  for (std::string& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  const int flags = O_WRONLY | O_CREAT | (run.append ? O_APPEND : O_TRUNC);
  const std::string log = std::filesystem::absolute(run.log).string();
  posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, log.c_str(), flags, 0644);
  posix_spawn_file_actions_adddup2(&actions, STDOUT_FILENO, STDERR_FILENO);
  posix_spawn_file_actions_addopen(&actions, STDIN_FILENO, "/dev/null", O_RDONLY, 0);
  if (!run.directory.empty()) {
    posix_spawn_file_actions_addchdir_np(&actions, run.directory.c_str());
  }
  pid_t pid = 0;
  const int rc = posix_spawnp(&pid, argv[0], &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  if (rc != 0) return -1;
  int status = 0;
  while (waitpid(pid, &status, 0) < 0) {
    if (errno != EINTR) {
      throw Error(fmt::format("waiting for {}: {}", run.arguments[0], std::strerror(errno)));
    }
  }
  if (WIFEXITED(status)) return WEXITSTATUS(status);
  return 128 + (WIFSIGNALED(status) ? WTERMSIG(status) : 0);
}

}  // namespace pebbledem
