// A set of files that belong together in one folder (an evaluation split's reports: tables,
// predictions, curve, plot, answers): written into a staging folder first, then renamed into place
// together, so a failure while writing (a full disk, a bad value) replaces none of the previous set.
//
//   StagedFiles staged(out_dir);                      // out_dir/.staged.tmp.<pid>/
//   write_text_atomically(staged.path("val.md"), …);  // any writer, any number of files
//   staged.commit();                                  // renames each into out_dir, removes staging
//
// Renames within one filesystem allocate no data blocks, so once staging is complete the commit
// cannot fail for lack of space. Commits into one folder are serialised (flock on the folder), so
// two writers of the same set leave one writer's whole set. A kill during staging leaves only the
// staging folder, removed the next time a StagedFiles writes into that folder (nothing else in it
// is touched).
#pragma once

#include <string>

namespace motif {

class StagedFiles {
 public:
  explicit StagedFiles(std::string dir);  // creates dir and its staging folder
  ~StagedFiles();                         // removes the staging folder unless committed
  StagedFiles(const StagedFiles&) = delete;
  StagedFiles& operator=(const StagedFiles&) = delete;

  // Where to write `name` (a bare file name, or a stem a writer adds suffixes to): inside the
  // staging folder.
  std::string path(const std::string& name) const;
  // Renames every file in the staging folder into dir (replacing files of the same name) and
  // removes the staging folder.
  void commit();

 private:
  std::string dir_, staging_;
  bool committed_ = false;
};

}  // namespace motif
