// A field in the SNAP and LOAD frames of porousIcoFoam's coupled mode (FRAMES.md): the
// internal values (u64 count, values), then each patch of the boundary field (u64 number of
// patches; per patch a u64 count and the values), every number as it is in memory.

#ifndef porousIcoFoam_fieldFrames_H
#define porousIcoFoam_fieldFrames_H

#include "fifoChannel.H"

namespace porousCoupling
{

template<class Type, template<class> class PatchField, class GeoMesh>
void putField
(
    FifoChannel& channel,
    const Foam::GeometricField<Type, PatchField, GeoMesh>& f
)
{
    const Foam::Field<Type>& in = f.primitiveField();
    channel.put(std::uint64_t(in.size()));
    channel.putBytes(in.cdata(), sizeof(Type)*in.size());
    const auto& bf = f.boundaryField();
    channel.put(std::uint64_t(bf.size()));
    forAll(bf, patchi)
    {
        channel.put(std::uint64_t(bf[patchi].size()));
        channel.putBytes(bf[patchi].cdata(), sizeof(Type)*bf[patchi].size());
    }
}

// The count announced for `what` of field `name` must be `expected` (the case's mesh).
inline void expectCount
(
    FifoChannel& channel,
    std::size_t expected,
    const std::string& name,
    const std::string& what
)
{
    const std::uint64_t k = channel.read<std::uint64_t>("LOAD count");
    if (k != expected)
    {
        fail
        (
            "LOAD frame: " + name + " " + what + " has " + std::to_string(k)
          + " values, the case has " + std::to_string(expected),
            exitFrame
        );
    }
}

template<class Type, template<class> class PatchField, class GeoMesh>
void getField
(
    FifoChannel& channel,
    Foam::GeometricField<Type, PatchField, GeoMesh>& f,
    const std::string& name
)
{
    Foam::Field<Type>& in = f.primitiveFieldRef();
    expectCount(channel, in.size(), name, "internal field");
    channel.readExact(in.data(), sizeof(Type)*in.size(), "LOAD field");
    auto& bf = f.boundaryFieldRef();
    expectCount(channel, bf.size(), name, "patch list");
    forAll(bf, patchi)
    {
        expectCount(channel, bf[patchi].size(), name, "patch " + std::to_string(patchi));
        Foam::Field<Type> v(bf[patchi].size());
        channel.readExact(v.data(), sizeof(Type)*v.size(), "LOAD patch");
        bf[patchi] == v;
    }
}


//- Reads a field of a LOAD frame that a serial solver does not use (the fourth field,
//  FRAMES.md: the flux between the ranks of a parallel run): its internal values are
//  returned, its patches (none are written) skipped. At most 64 M values.
inline Foam::scalarList readSkippable(FifoChannel& channel, const char* name)
{
    const std::uint64_t k = channel.read<std::uint64_t>("LOAD count");
    if (k > (std::uint64_t(1) << 26))
    {
        fail(std::string("LOAD frame: ") + name + " has " + std::to_string(k) + " values", exitFrame);
    }
    Foam::scalarList v(static_cast<Foam::label>(k));
    channel.readExact(v.data(), sizeof(double)*v.size(), "LOAD field");
    const std::uint64_t np = channel.read<std::uint64_t>("LOAD count");
    for (std::uint64_t i = 0; i < np; ++i)
    {
        const std::uint64_t n = channel.read<std::uint64_t>("LOAD count");
        if (n > (std::uint64_t(1) << 26))
        {
            fail(std::string("LOAD frame: ") + name + " patch too large", exitFrame);
        }
        std::vector<double> skip(n);
        channel.readExact(skip.data(), sizeof(double)*n, "LOAD patch");
    }
    return v;
}

} // namespace porousCoupling

#endif
