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
//
// In a parallel run (-parallel) the master rank alone opens the pipes; the frames carry the
// undecomposed mesh's fields, gathered and scattered by ProcMap (parallelExchange.H), and
// every rank takes part in each step, save and load.
{
    using namespace porousCoupling;
    static_assert(sizeof(vector) == 3*sizeof(double), "vector must be 3 packed doubles");
    static_assert(sizeof(scalar) == sizeof(double), "porousIcoFoam needs WM_DP");

    const bool par = Pstream::parRun();
    const bool master = Pstream::master();
    if (par)
    {
        // A coupling error on the master must end every rank (MPI_Abort with its code).
        failExitHook() = [](int code) { Foam::UPstream::exit(code); };
    }
    autoPtr<ProcMap> procMap;
    if (par)
    {
        procMap.reset(new ProcMap(mesh));
    }
    const label nCells = par ? procMap->nGlobalCells() : mesh.nCells();
    const std::uint64_t nc = std::uint64_t(nCells);
    FifoChannel channel;
    channel.setSpinWait(couplingSpinWait);

    // The cells of every rank in global order on the master (serial: the field itself).
    auto putCells = [&](const auto& local)
    {
        using Type = typename std::decay<decltype(local[0])>::type;
        if (!par)
        {
            channel.putBytes(local.cdata(), sizeof(Type)*local.size());
            return;
        }
        const List<Type> global = procMap->gatherCells(local);
        if (master) channel.putBytes(global.cdata(), sizeof(Type)*global.size());
    };

    auto checkFinite = [](const UList<scalar>& f, const char* name, scalar lower)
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
    auto checkVectors = [](const UList<vector>& f, const char* name, scalar)
    {
        forAll(f, i)
        {
            const vector& v = f[i];
            if (!std::isfinite(v.x()) || !std::isfinite(v.y()) || !std::isfinite(v.z()))
            {
                fail
                (
                    std::string("INPUT frame: ") + name + "[" + std::to_string(i)
                  + "] is not finite",
                    exitFrame
                );
            }
        }
    };
    // Reads the global cell values of an INPUT field (master), checks them and gives every
    // rank its cells.
    auto readCells = [&](auto& local, const char* name, auto check, scalar lower)
    {
        using Type = typename std::decay<decltype(local[0])>::type;
        const std::string what = std::string("INPUT ") + name;
        if (!par)
        {
            channel.readExact(local.data(), sizeof(Type)*local.size(), what.c_str());
            check(local, name, lower);
            return;
        }
        List<Type> global(master ? nCells : 0);
        if (master)
        {
            channel.readExact(global.data(), sizeof(Type)*global.size(), what.c_str());
            check(global, name, lower);
        }
        procMap->scatterCells<Type>(global, local);
    };

    if (master)
    {
        channel.openOutput(couplingOutput);
        channel.begin(magicMesh);
        channel.put(nc);
    }
    putCells(mesh.C().primitiveField());
    putCells(mesh.V().field());
    if (master)
    {
        channel.flush();
        channel.openInput(couplingInput);
    }
    Info<< "Sent MESH frame (" << nCells << " cells";
    if (par)
    {
        Info<< " on " << Pstream::nProcs() << " ranks";
    }
    Info<< "); waiting for INPUT frames\n" << endl;

    const label startIndex = runTime.timeIndex();
    const int infoLevel = messageStream::level;
    std::uint64_t frames = 0;

    while (true)
    {
        // The master reads the frame's magic (and an INPUT frame's header); every rank
        // learns them.
        std::uint32_t magic = 0;
        std::uint64_t step = 0;
        double time = 0;
        double dt = 0;
        if (master)
        {
            magic = channel.readMagic();
            if (magic == magicInput)
            {
                step = channel.read<std::uint64_t>("INPUT step");
                time = channel.read<double>("INPUT time");
                dt = channel.read<double>("INPUT dt");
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
            }
            else if (magic == magicLoad)
            {
                step = channel.read<std::uint64_t>("LOAD time index");
                time = channel.read<double>("LOAD time");
                if (!std::isfinite(time))
                {
                    fail("LOAD frame: invalid time " + std::to_string(time), exitFrame);
                }
            }
            else if (magic != magicSave && magic != magicEnd)
            {
                fail
                (
                    "bad frame magic " + hex32(magic) + " (expected INPUT "
                  + hex32(magicInput) + ", SAVE " + hex32(magicSave) + ", LOAD "
                  + hex32(magicLoad) + " or END " + hex32(magicEnd) + ")",
                    exitFrame
                );
            }
        }
        if (par)
        {
            // Exact: the magic and step are integers below 2^53, the times binary64 copies.
            scalarList head(4);
            head[0] = scalar(magic);
            head[1] = scalar(step);
            head[2] = time;
            head[3] = dt;
            Pstream::scatter(head);
            magic = std::uint32_t(head[0]);
            step = std::uint64_t(head[1]);
            time = head[2];
            dt = head[3];
        }

        if (magic == magicSave)
        {
            // The state a step leaves for the next: U (with U.oldTime() taken from it at
            // the next time increment), p (the next solve's initial guess and boundary
            // values) and the superficial flux phi (phi.oldTime() of the next step).
            if (master)
            {
                channel.begin(magicSnapshot);
                channel.put(std::uint64_t(runTime.timeIndex()));
                channel.put(double(runTime.value()));
            }
            if (par)
            {
                procMap->putVolField(channel, U);
                procMap->putVolField(channel, p);
                procMap->putFlux(channel, phi);
                procMap->putProcessorFaces(channel, phi);
            }
            else
            {
                putField(channel, U);
                putField(channel, p);
                putField(channel, phi);
                // No faces between ranks: an empty fourth field.
                channel.put(std::uint64_t(0));
                channel.put(std::uint64_t(0));
            }
            if (master) channel.flush();
            continue;
        }
        if (magic == magicLoad)
        {
            runTime.setTime(time, label(step));
            if (par)
            {
                procMap->getVolField(channel, U, "U");
                procMap->getVolField(channel, p, "p");
                procMap->getFlux(channel, phi);
                procMap->getProcessorFaces(channel, phi);
            }
            else
            {
                getField(channel, U, "U");
                getField(channel, p, "p");
                getField(channel, phi, "phi");
                readSkippable(channel, "phi between ranks");
            }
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

        messageStream::level =
            (frames % std::uint64_t(couplingLogInterval) == 0) ? infoLevel : 0;

        runTime.setDeltaT(dt, false);
        ++runTime;
        runTime.setTime(time, runTime.timeIndex());

        readCells(n.primitiveFieldRef(), "n", checkFinite, VSMALL);
        readCells(nOld.primitiveFieldRef(), "nOld", checkFinite, VSMALL);
        readCells(Ksl.primitiveFieldRef(), "Ksl", checkFinite, 0);
        readCells(Up.primitiveFieldRef(), "Up", checkVectors, 0);
        n.correctBoundaryConditions();
        nOld.correctBoundaryConditions();
        Ksl.correctBoundaryConditions();
        Up.correctBoundaryConditions();

        Info<< "Time = " << runTime.timeName() << " (coupled step " << step << ")"
            << nl << endl;

        #include "porousStep.H"

        if (master)
        {
            channel.begin(magicOutput);
            channel.put(step);
            channel.put(double(runTime.value()));
            channel.put(nc);
        }
        putCells(U.primitiveField());
        putCells(p.primitiveField());
        putCells(gradp.primitiveField());
        if (master)
        {
            channel.put(double(sumLocalContErr));
            channel.put(double(maxCourant));
            channel.flush();
        }

        runTime.write();
        runTime.printExecutionTime(Info);
        ++frames;
    }
    messageStream::level = infoLevel;
}
