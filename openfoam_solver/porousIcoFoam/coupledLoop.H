// Coupled mode: per-step exchange with the driver through two FIFOs (frames: FRAMES.md).
//
//   MESH   -> once, after the output pipe is open
//   loop:  INPUT <- (n, nOld, Ksl, Up, time, dt); one PISO step; OUTPUT -> (U, p, grad p, ...)
//          SAVE  <- between steps: SNAP -> (time index, time, U, p, phi with their patch values)
//          LOAD  <- before the first step of a resumed run: the SNAP payload, put back
//   END    <- final time folder written, exit 0
//
// The frame's dt is the step's time step and its time the end-of-step time (they override
// controlDict's deltaT); time folders are still written at controlDict's writeInterval.
{
    using namespace porousCoupling;
    static_assert(sizeof(vector) == 3*sizeof(double), "vector must be 3 packed doubles");
    static_assert(sizeof(scalar) == sizeof(double), "porousIcoFoam needs WM_DP");

    const label nCells = mesh.nCells();
    const std::uint64_t nc = std::uint64_t(nCells);
    FifoChannel channel;
    channel.setSpinWait(couplingSpinWait);

    channel.openOutput(couplingOutput);
    channel.begin(magicMesh);
    channel.put(nc);
    channel.putBytes(mesh.C().primitiveField().cdata(), 3*sizeof(double)*nCells);
    channel.putBytes(mesh.V().field().cdata(), sizeof(double)*nCells);
    channel.flush();
    channel.openInput(couplingInput);
    Info<< "Sent MESH frame (" << nCells << " cells); waiting for INPUT frames\n" << endl;

    const label startIndex = runTime.timeIndex();
    const int infoLevel = messageStream::level;
    std::uint64_t frames = 0;

    auto checkFinite = [](const scalarField& f, const char* name, scalar lower)
    {
        forAll(f, i)
        {
            if (!std::isfinite(f[i]) || f[i] < lower)
            {
                fail
                (
                    std::string("INPUT frame: ") + name + "[" + std::to_string(i)
                  + "] = " + std::to_string(f[i]) + " is invalid",
                    exitFrame
                );
            }
        }
    };

    while (true)
    {
        const std::uint32_t magic = channel.readMagic();
        if (magic == magicSave)
        {
            // The state a step leaves for the next: U (with U.oldTime() taken from it at
            // the next time increment), p (the next solve's initial guess and boundary
            // values) and the superficial flux phi (phi.oldTime() of the next step).
            channel.begin(magicSnapshot);
            channel.put(std::uint64_t(runTime.timeIndex()));
            channel.put(double(runTime.value()));
            putField(channel, U);
            putField(channel, p);
            putField(channel, phi);
            channel.flush();
            continue;
        }
        if (magic == magicLoad)
        {
            const std::uint64_t index = channel.read<std::uint64_t>("LOAD time index");
            const double time = channel.read<double>("LOAD time");
            if (!std::isfinite(time))
            {
                fail("LOAD frame: invalid time " + std::to_string(time), exitFrame);
            }
            runTime.setTime(time, label(index));
            getField(channel, U, "U");
            getField(channel, p, "p");
            getField(channel, phi, "phi");
            // The old-time fields exist from here on, as in a run that never stopped: the
            // next time increment stores U, phi and n as they are now, before the step
            // touches them (its superficial inlets set U's boundary values first).
            U.oldTime();
            phi.oldTime();
            n.oldTime();
            Info<< "LOAD frame: continuing from time " << runTime.timeName()
                << " (time index " << runTime.timeIndex() << ")" << nl << endl;
            continue;
        }
        if (magic == magicEnd)
        {
            messageStream::level = infoLevel;
            Info<< "END frame after " << frames << " steps" << endl;
            if (runTime.timeIndex() != startIndex)
            {
                runTime.writeNow();
            }
            break;
        }
        if (magic != magicInput)
        {
            fail
            (
                "bad frame magic " + hex32(magic) + " (expected INPUT "
              + hex32(magicInput) + ", SAVE " + hex32(magicSave) + ", LOAD "
              + hex32(magicLoad) + " or END " + hex32(magicEnd) + ")",
                exitFrame
            );
        }
        const std::uint64_t step = channel.read<std::uint64_t>("INPUT step");
        const double time = channel.read<double>("INPUT time");
        const double dt = channel.read<double>("INPUT dt");
        const std::uint64_t inCells = channel.read<std::uint64_t>("INPUT ncells");
        if (inCells != nc)
        {
            fail
            (
                "INPUT frame for " + std::to_string(inCells) + " cells, the mesh has "
              + std::to_string(nc),
                exitFrame
            );
        }
        if (!std::isfinite(time) || !std::isfinite(dt) || !(dt > 0))
        {
            fail
            (
                "INPUT frame: invalid time " + std::to_string(time) + " or dt "
              + std::to_string(dt),
                exitFrame
            );
        }

        messageStream::level =
            (frames % std::uint64_t(couplingLogInterval) == 0) ? infoLevel : 0;

        runTime.setDeltaT(dt, false);
        ++runTime;
        runTime.setTime(time, runTime.timeIndex());

        channel.readExact(n.primitiveFieldRef().data(), sizeof(double)*nCells, "INPUT n");
        channel.readExact(nOld.primitiveFieldRef().data(), sizeof(double)*nCells, "INPUT nOld");
        channel.readExact(Ksl.primitiveFieldRef().data(), sizeof(double)*nCells, "INPUT Ksl");
        channel.readExact(Up.primitiveFieldRef().data(), 3*sizeof(double)*nCells, "INPUT Up");
        checkFinite(n.primitiveField(), "n", VSMALL);
        checkFinite(nOld.primitiveField(), "nOld", VSMALL);
        checkFinite(Ksl.primitiveField(), "Ksl", 0);
        forAll(Up, i)
        {
            const vector& v = Up[i];
            if (!std::isfinite(v.x()) || !std::isfinite(v.y()) || !std::isfinite(v.z()))
            {
                fail("INPUT frame: Up[" + std::to_string(i) + "] is not finite", exitFrame);
            }
        }
        n.correctBoundaryConditions();
        nOld.correctBoundaryConditions();
        Ksl.correctBoundaryConditions();
        Up.correctBoundaryConditions();

        Info<< "Time = " << runTime.timeName() << " (coupled step " << step << ")"
            << nl << endl;

        #include "porousStep.H"

        channel.begin(magicOutput);
        channel.put(step);
        channel.put(double(runTime.value()));
        channel.put(nc);
        channel.putBytes(U.primitiveField().cdata(), 3*sizeof(double)*nCells);
        channel.putBytes(p.primitiveField().cdata(), sizeof(double)*nCells);
        channel.putBytes(gradp.primitiveField().cdata(), 3*sizeof(double)*nCells);
        channel.put(double(sumLocalContErr));
        channel.put(double(maxCourant));
        channel.flush();

        runTime.write();
        runTime.printExecutionTime(Info);
        ++frames;
    }
    messageStream::level = infoLevel;
}
