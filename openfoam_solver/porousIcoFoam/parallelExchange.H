// Coupled mode of a decomposed case (mpirun -np P porousIcoFoam -parallel -fifo <dir>):
// the master rank alone talks to the driver, and every frame carries the fields of the
// whole (undecomposed) mesh in its cell order, so the driver cannot tell a parallel run from
// a serial one (FRAMES.md, "Parallel runs").
//
//   MESH, OUTPUT: each rank sends its cells' values to the master, which puts them at their
//                 global cell (constant/polyMesh/cellProcAddressing of each processor folder);
//   INPUT:        the master reads the global arrays, checks them and sends each rank its cells;
//   SNAP, LOAD:   the fields in the global mesh's layout: cells in global order, each patch of
//                 the undecomposed mesh with its faces in global order, phi on the global
//                 internal faces (a face a rank holds flipped has its flux negated; a face
//                 on a processor boundary is taken from either side) -- a checkpoint of a run on
//                 P ranks resumes on any other number, serial included.
//
// All ranks call every function here in the same order; the master does the FIFO I/O.
// decomposePar keeps the patches of the undecomposed mesh first and in order on every
// processor, and appends the processor patches; faceProcAddressing holds, for each local
// face, 1 + its global face, negated when the local face is the global one flipped.

#ifndef porousIcoFoam_parallelExchange_H
#define porousIcoFoam_parallelExchange_H

#include "fvCFD.H"
#include "processorPolyPatch.H"
#include "labelIOList.H"
#include "processorFvPatch.H"
#include "fifoChannel.H"
#include "fieldFrames.H"

namespace porousCoupling
{

class ProcMap
{
    // Per rank (master only): global cell of each local cell.
    Foam::List<Foam::labelList> cellAddr_;
    // Per rank (master only): signed 1-based global face of each local face.
    Foam::List<Foam::labelList> faceAddr_;
    // Per rank (master only): local start and size of each patch.
    Foam::List<Foam::labelList> patchStart_;
    Foam::List<Foam::labelList> patchSize_;
    // Per rank (master only): local internal faces.
    Foam::labelList nInternal_;
    // Patches of the undecomposed mesh (the leading patches of every rank).
    Foam::label nGlobalPatches_ = 0;
    // Global: cells, internal faces, first face and size of each undecomposed patch.
    Foam::label nGlobalCells_ = 0;
    Foam::label nGlobalInternal_ = 0;
    Foam::labelList globalPatchStart_;
    Foam::labelList globalPatchSize_;

    static Foam::label globalFace(Foam::label signedAddr)
    {
        return Foam::mag(signedAddr) - 1;
    }

    static Foam::scalar flip(Foam::label signedAddr)
    {
        return signedAddr < 0 ? -1.0 : 1.0;
    }

    // Sends `local` to the master; on the master, `receive(rank, values)` for every rank.
    template<class Type, class Receive>
    static void toMaster(const Foam::UList<Type>& local, Receive receive)
    {
        using namespace Foam;
        if (Pstream::master())
        {
            receive(0, local);
            for (label proci = 1; proci < Pstream::nProcs(); ++proci)
            {
                IPstream from(Pstream::commsTypes::scheduled, proci);
                List<Type> part(from);
                receive(proci, part);
            }
        }
        else
        {
            OPstream to(Pstream::commsTypes::scheduled, Pstream::masterNo());
            to << local;
        }
    }

    // On the master, `make(rank, values)` fills each rank's values; every rank gets its own.
    template<class Type, class Make>
    static Foam::List<Type> fromMaster(Make make)
    {
        using namespace Foam;
        if (Pstream::master())
        {
            for (label proci = 1; proci < Pstream::nProcs(); ++proci)
            {
                List<Type> part;
                make(proci, part);
                OPstream to(Pstream::commsTypes::scheduled, proci);
                to << part;
            }
            List<Type> mine;
            make(0, mine);
            return mine;
        }
        IPstream from(Pstream::commsTypes::scheduled, Pstream::masterNo());
        return List<Type>(from);
    }

public:

    //- Reads each rank's addressing and gathers it on the master.
    explicit ProcMap(const Foam::fvMesh& mesh)
    {
        using namespace Foam;
        auto readAddr = [&mesh](const word& name)
        {
            return labelIOList
            (
                IOobject
                (
                    name,
                    mesh.facesInstance(),
                    mesh.meshSubDir,
                    mesh,
                    IOobject::MUST_READ,
                    IOobject::NO_WRITE,
                    false
                )
            );
        };
        const labelIOList cellAddr(readAddr("cellProcAddressing"));
        const labelIOList faceAddr(readAddr("faceProcAddressing"));
        const polyBoundaryMesh& bm = mesh.boundaryMesh();
        labelList starts(bm.size());
        labelList sizes(bm.size());
        label nGlobalPatches = bm.size();
        forAll(bm, patchi)
        {
            starts[patchi] = bm[patchi].start();
            // The size of the patch fields: none on an empty patch.
            sizes[patchi] = mesh.boundary()[patchi].size();
            if (isA<processorPolyPatch>(bm[patchi]) && patchi < nGlobalPatches)
            {
                nGlobalPatches = patchi;
            }
        }
        nGlobalPatches_ = nGlobalPatches;

        const label nProcs = Pstream::nProcs();
        if (Pstream::master())
        {
            cellAddr_.setSize(nProcs);
            faceAddr_.setSize(nProcs);
            patchStart_.setSize(nProcs);
            patchSize_.setSize(nProcs);
            nInternal_.setSize(nProcs);
        }
        toMaster<label>(cellAddr, [this](label r, const UList<label>& v) { cellAddr_[r] = v; });
        toMaster<label>(faceAddr, [this](label r, const UList<label>& v) { faceAddr_[r] = v; });
        toMaster<label>(starts, [this](label r, const UList<label>& v) { patchStart_[r] = v; });
        toMaster<label>(sizes, [this](label r, const UList<label>& v) { patchSize_[r] = v; });
        const labelList nInt(1, mesh.nInternalFaces());
        toMaster<label>(nInt, [this](label r, const UList<label>& v) { nInternal_[r] = v[0]; });

        if (Pstream::master())
        {
            globalPatchStart_.setSize(nGlobalPatches_, labelMax);
            globalPatchSize_.setSize(nGlobalPatches_, 0);
            label maxInternal = -1;
            for (label r = 0; r < nProcs; ++r)
            {
                nGlobalCells_ += cellAddr_[r].size();
                for (label f = 0; f < nInternal_[r]; ++f)
                {
                    maxInternal = max(maxInternal, globalFace(faceAddr_[r][f]));
                }
                for (label g = 0; g < nGlobalPatches_; ++g)
                {
                    globalPatchSize_[g] += patchSize_[r][g];
                    for (label k = 0; k < patchSize_[r][g]; ++k)
                    {
                        globalPatchStart_[g] = min
                        (
                            globalPatchStart_[g],
                            globalFace(faceAddr_[r][patchStart_[r][g] + k])
                        );
                    }
                }
                for (label q = nGlobalPatches_; q < patchStart_[r].size(); ++q)
                {
                    for (label k = 0; k < patchSize_[r][q]; ++k)
                    {
                        maxInternal = max
                        (
                            maxInternal,
                            globalFace(faceAddr_[r][patchStart_[r][q] + k])
                        );
                    }
                }
            }
            nGlobalInternal_ = maxInternal + 1;
            for (label g = 0; g < nGlobalPatches_; ++g)
            {
                if (globalPatchSize_[g] == 0) globalPatchStart_[g] = 0;
            }
        }
    }

    //- Cells of the undecomposed mesh (master only).
    Foam::label nGlobalCells() const
    {
        return nGlobalCells_;
    }

    //- The local cell values of every rank, in global cell order on the master.
    template<class Type>
    Foam::List<Type> gatherCells(const Foam::UList<Type>& local) const
    {
        using namespace Foam;
        List<Type> global(Pstream::master() ? nGlobalCells_ : 0);
        toMaster<Type>(local, [&](label r, const UList<Type>& v)
        {
            const labelList& addr = cellAddr_[r];
            if (v.size() != addr.size())
            {
                fail("rank " + std::to_string(r) + " sent a wrong cell count", exitFrame);
            }
            forAll(addr, i) global[addr[i]] = v[i];
        });
        return global;
    }

    //- Each rank's cells of `global` (read on the master only) into `local`.
    template<class Type>
    void scatterCells(const Foam::UList<Type>& global, Foam::UList<Type>& local) const
    {
        using namespace Foam;
        const List<Type> mine = fromMaster<Type>([&](label r, List<Type>& part)
        {
            const labelList& addr = cellAddr_[r];
            part.setSize(addr.size());
            forAll(addr, i) part[i] = global[addr[i]];
        });
        if (mine.size() != local.size())
        {
            fail("the master sent a wrong cell count", exitFrame);
        }
        forAll(mine, i) local[i] = mine[i];
    }

    //- Writes `f` in the layout of putField (fieldFrames.H) for the undecomposed mesh.
    template<class Type>
    void putVolField
    (
        FifoChannel& channel,
        const Foam::GeometricField<Type, Foam::fvPatchField, Foam::volMesh>& f
    ) const
    {
        using namespace Foam;
        const List<Type> internal = gatherCells(f.primitiveField());
        if (Pstream::master())
        {
            channel.put(std::uint64_t(internal.size()));
            channel.putBytes(internal.cdata(), sizeof(Type)*internal.size());
            channel.put(std::uint64_t(nGlobalPatches_));
        }
        for (label g = 0; g < nGlobalPatches_; ++g)
        {
            List<Type> global(Pstream::master() ? globalPatchSize_[g] : 0);
            toMaster<Type>(f.boundaryField()[g], [&](label r, const UList<Type>& v)
            {
                forAll(v, k)
                {
                    const label gf = globalFace(faceAddr_[r][patchStart_[r][g] + k]);
                    global[gf - globalPatchStart_[g]] = v[k];
                }
            });
            if (Pstream::master())
            {
                channel.put(std::uint64_t(global.size()));
                channel.putBytes(global.cdata(), sizeof(Type)*global.size());
            }
        }
    }

    //- Writes the face flux `phi` in the layout of putField for the undecomposed mesh.
    void putFlux(FifoChannel& channel, const Foam::surfaceScalarField& phi) const
    {
        using namespace Foam;
        const bool master = Pstream::master();
        scalarList internal(master ? nGlobalInternal_ : 0);
        // The local internal faces, then the faces of the processor patches.
        scalarList mine(phi.primitiveField());
        forAll(phi.boundaryField(), q)
        {
            if (q >= nGlobalPatches_) mine.append(phi.boundaryField()[q]);
        }
        toMaster<scalar>(mine, [&](label r, const UList<scalar>& v)
        {
            label k = 0;
            for (label f = 0; f < nInternal_[r]; ++f, ++k)
            {
                const label a = faceAddr_[r][f];
                internal[globalFace(a)] = flip(a)*v[k];
            }
            for (label q = nGlobalPatches_; q < patchStart_[r].size(); ++q)
            {
                for (label j = 0; j < patchSize_[r][q]; ++j, ++k)
                {
                    const label a = faceAddr_[r][patchStart_[r][q] + j];
                    internal[globalFace(a)] = flip(a)*v[k];
                }
            }
        });
        if (master)
        {
            channel.put(std::uint64_t(internal.size()));
            channel.putBytes(internal.cdata(), sizeof(scalar)*internal.size());
            channel.put(std::uint64_t(nGlobalPatches_));
        }
        for (label g = 0; g < nGlobalPatches_; ++g)
        {
            scalarList global(master ? globalPatchSize_[g] : 0);
            toMaster<scalar>(phi.boundaryField()[g], [&](label r, const UList<scalar>& v)
            {
                forAll(v, k)
                {
                    const label a = faceAddr_[r][patchStart_[r][g] + k];
                    global[globalFace(a) - globalPatchStart_[g]] = flip(a)*v[k];
                }
            });
            if (master)
            {
                channel.put(std::uint64_t(global.size()));
                channel.putBytes(global.cdata(), sizeof(scalar)*global.size());
            }
        }
    }

private:

    // Reads (master) a field of the LOAD frame: its internal values and its patches, the
    // counts checked against the undecomposed mesh.
    template<class Type>
    void readGlobal
    (
        FifoChannel& channel,
        const std::string& name,
        Foam::label nInternal,
        Foam::List<Type>& internal,
        Foam::List<Foam::List<Type>>& patches
    ) const
    {
        using namespace Foam;
        if (!Pstream::master()) return;
        expectCount(channel, nInternal, name, "internal field");
        internal.setSize(nInternal);
        channel.readExact(internal.data(), sizeof(Type)*internal.size(), "LOAD field");
        expectCount(channel, nGlobalPatches_, name, "patch list");
        patches.setSize(nGlobalPatches_);
        for (label g = 0; g < nGlobalPatches_; ++g)
        {
            expectCount(channel, globalPatchSize_[g], name, "patch " + std::to_string(g));
            patches[g].setSize(globalPatchSize_[g]);
            channel.readExact(patches[g].data(), sizeof(Type)*patches[g].size(), "LOAD patch");
        }
    }

    // Each rank's faces of the global patches (master) into its leading patches.
    template<class Type, class PatchFieldList>
    void scatterPatches
    (
        const Foam::List<Foam::List<Type>>& patches,
        PatchFieldList& bf,
        bool flux
    ) const
    {
        using namespace Foam;
        for (label g = 0; g < nGlobalPatches_; ++g)
        {
            const List<Type> mine = fromMaster<Type>([&](label r, List<Type>& part)
            {
                part.setSize(patchSize_[r][g]);
                forAll(part, k)
                {
                    const label a = faceAddr_[r][patchStart_[r][g] + k];
                    part[k] = patches[g][globalFace(a) - globalPatchStart_[g]];
                    if (flux && a < 0) part[k] = -part[k];
                }
            });
            bf[g] == Field<Type>(mine);
        }
    }

public:

    //- Reads a volume field of a LOAD frame (master) and sets every rank's part; the
    //  processor patches are then evaluated from the neighbours' cells.
    template<class Type>
    void getVolField
    (
        FifoChannel& channel,
        Foam::GeometricField<Type, Foam::fvPatchField, Foam::volMesh>& f,
        const std::string& name
    ) const
    {
        using namespace Foam;
        List<Type> internal;
        List<List<Type>> patches;
        readGlobal(channel, name, nGlobalCells_, internal, patches);
        scatterCells<Type>(internal, f.primitiveFieldRef());
        f.correctBoundaryConditions();
        scatterPatches(patches, f.boundaryFieldRef(), false);
    }

    //- Reads the face flux of a LOAD frame (master) and sets every rank's faces.
    void getFlux(FifoChannel& channel, Foam::surfaceScalarField& phi) const
    {
        using namespace Foam;
        scalarList internal;
        List<scalarList> patches;
        readGlobal(channel, "phi", nGlobalInternal_, internal, patches);
        const scalarList mine = fromMaster<scalar>([&](label r, scalarList& part)
        {
            part.clear();
            for (label f = 0; f < nInternal_[r]; ++f)
            {
                const label a = faceAddr_[r][f];
                part.append(flip(a)*internal[globalFace(a)]);
            }
            for (label q = nGlobalPatches_; q < patchStart_[r].size(); ++q)
            {
                for (label j = 0; j < patchSize_[r][q]; ++j)
                {
                    const label a = faceAddr_[r][patchStart_[r][q] + j];
                    part.append(flip(a)*internal[globalFace(a)]);
                }
            }
        });
        const label nInt = phi.primitiveField().size();
        label k = 0;
        scalarField& in = phi.primitiveFieldRef();
        for (label f = 0; f < nInt; ++f) in[f] = mine[k++];
        auto& bf = phi.boundaryFieldRef();
        forAll(bf, q)
        {
            if (q < nGlobalPatches_) continue;
            scalarField v(bf[q].size());
            forAll(v, j) v[j] = mine[k++];
            bf[q] == v;
        }
        scatterPatches(patches, bf, true);
    }

    //- The fourth field of a SNAP frame in a parallel run: the flux on the faces between
    //  ranks as each rank holds it (ranks in order, their processor patches in order), no
    //  patches. The two sides of such a face compute its flux separately, so they may
    //  differ in the last bit from each other's negation; a run resumed on the same
    //  decomposition gets both back exactly (getProcessorFaces).
    void putProcessorFaces(FifoChannel& channel, const Foam::surfaceScalarField& phi) const
    {
        using namespace Foam;
        scalarList mine;
        forAll(phi.boundaryField(), q)
        {
            if (q >= nGlobalPatches_) mine.append(phi.boundaryField()[q]);
        }
        scalarList all;
        toMaster<scalar>(mine, [&](label, const UList<scalar>& v) { all.append(v); });
        if (Pstream::master())
        {
            channel.put(std::uint64_t(all.size()));
            channel.putBytes(all.cdata(), sizeof(scalar)*all.size());
            channel.put(std::uint64_t(0));
        }
    }

    //- Reads the fourth field of a LOAD frame: on the decomposition it was saved on (the
    //  same count of faces between ranks) each rank's processor-face fluxes are set to
    //  their saved bits; otherwise (another number of ranks, a serial checkpoint) the
    //  global fluxes getFlux set stay.
    void getProcessorFaces(FifoChannel& channel, Foam::surfaceScalarField& phi) const
    {
        using namespace Foam;
        scalarList all;
        label total = 0;
        for (label r = 0; Pstream::master() && r < patchStart_.size(); ++r)
        {
            for (label q = nGlobalPatches_; q < patchStart_[r].size(); ++q)
            {
                total += patchSize_[r][q];
            }
        }
        label same = 0;
        if (Pstream::master())
        {
            all = readSkippable(channel, "phi between ranks");
            same = (all.size() == total) ? 1 : 0;
        }
        Pstream::scatter(same);
        if (!same) return;
        // Rank r's faces start after those of the ranks before it.
        labelList offset(Pstream::master() ? patchStart_.size() + 1 : 0, 0);
        for (label r = 0; r + 1 < offset.size(); ++r)
        {
            offset[r + 1] = offset[r];
            for (label q = nGlobalPatches_; q < patchStart_[r].size(); ++q)
            {
                offset[r + 1] += patchSize_[r][q];
            }
        }
        const scalarList mine = fromMaster<scalar>([&](label r, scalarList& part)
        {
            part = SubList<scalar>(all, offset[r + 1] - offset[r], offset[r]);
        });
        auto& bf = phi.boundaryFieldRef();
        label k = 0;
        forAll(bf, q)
        {
            if (q < nGlobalPatches_) continue;
            scalarField v(bf[q].size());
            forAll(v, j) v[j] = mine[k++];
            bf[q] == v;
        }
    }
};

} // namespace porousCoupling

#endif
