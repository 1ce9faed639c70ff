// SPDX-License-Identifier: BSD-3-Clause
/**
 * @file   vtkHexahedralThreads.h
 * @brief  vtkSMPTools::For on threads, whatever the default backend.
 *
 * Debian's VTK defaults to vtkSMPTools' sequential backend, which leaves all
 * cores but one idle: the packing, the cell classification and the CPU
 * path's rays then take up to twice as long on 2 cores, and a user would
 * have to know to set VTK_SMP_BACKEND_IN_USE. This runs the loop on the
 * STDThread backend where the default is Sequential and no backend was
 * chosen; a backend chosen with VTK_SMP_BACKEND_IN_USE, or any other
 * default, is kept.
 *
 * Internal to the module (not wrapped, not installed).
 */

#ifndef vtkHexahedralThreads_h
#define vtkHexahedralThreads_h

#include "vtkSMPTools.h"

#include <cstdlib>
#include <string>
#include <utility>

namespace vtkHexahedralThreads
{
/// vtkSMPTools::For(begin, end, grain, functor), on threads (see the file's
/// documentation): `grain` items a task, or 0 for the backend's choice
/// (on STDThread, 4 tasks a thread).
template <class Functor>
void For(vtkIdType begin, vtkIdType end, vtkIdType grain, Functor&& functor)
{
  const std::string backend = vtkSMPTools::GetBackend() ? vtkSMPTools::GetBackend() : "";
  const bool chosen = std::getenv("VTK_SMP_BACKEND_IN_USE") != nullptr;
  const vtkSMPTools::Config config(chosen || backend != "Sequential" ? backend : "STDThread");
  vtkSMPTools::LocalScope(config, [&]() { vtkSMPTools::For(begin, end, grain, functor); });
}

/// The same with the backend's grain.
template <class Functor>
void For(vtkIdType begin, vtkIdType end, Functor&& functor)
{
  For(begin, end, 0, std::forward<Functor>(functor));
}
}

#endif
