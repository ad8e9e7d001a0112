// lcdr-spy --check SECONDS: lcm-spy's channel table without a display.
//
// Listens on the LCM URL for SECONDS and resolves every channel's messages exactly as
// lcm.spy.Spy does (lcm.spy.Spy$MySubscriber in lcm 1.3.1): the first 8 bytes of a message
// are the type fingerprint, lcm.spy.LCMTypeDatabase (the class path scan lcm-spy itself uses,
// which prints "Found N LCM types") maps it to a class, and the class's DataInput constructor
// decodes the message. A channel whose fingerprint matches no class is what lcm-spy's table
// shows as "?? <fingerprint>"; a decode failure is what it counts as "Undecodable".
//
// Output: one line per channel, "CHANNEL TYPE MESSAGES UNDECODABLE", TYPE as lcm-spy shows it,
// then a summary. Exit code 0: at least one message, every channel known and every message
// decoded; 1 otherwise (the reason is printed); 2: bad arguments.
package lcdrspy;

import java.io.DataInput;
import java.lang.reflect.Constructor;
import java.util.Map;
import java.util.TreeMap;

import lcm.lcm.LCM;
import lcm.lcm.LCMDataInputStream;
import lcm.lcm.LCMSubscriber;
import lcm.spy.LCMTypeDatabase;

public final class SpyCheck {
  private static final class Channel {
    long fingerprint;
    Class<?> cls;           // null: no class with this fingerprint ("??" in lcm-spy)
    boolean fingerprintChanged;
    long received;
    long undecodable;
    String firstError;
  }

  private static boolean done;   // guarded by the channel map's lock

  private SpyCheck() {}

  public static void main(String[] args) throws Exception {
    if (args.length != 2) {
      System.err.println("usage: SpyCheck LCM_URL SECONDS");
      System.exit(2);
    }
    final String url = args[0];
    final double seconds;
    try {
      seconds = Double.parseDouble(args[1]);
    } catch (NumberFormatException e) {
      System.err.println("SpyCheck: SECONDS must be a number, got '" + args[1] + "'");
      System.exit(2);
      return;
    }
    if (!(seconds > 0) || Double.isInfinite(seconds)) {
      System.err.println("SpyCheck: SECONDS must be a finite number > 0, got '" + args[1] + "'");
      System.exit(2);
    }

    final LCMTypeDatabase types = new LCMTypeDatabase();   // prints "Found N LCM types"
    final Map<String, Channel> channels = new TreeMap<>();
    final LCM lcm = new LCM(url);
    lcm.subscribeAll(new LCMSubscriber() {
      @Override
      public void messageReceived(LCM l, String name, LCMDataInputStream ins) {
        // LCM's own start-up probe (every udpm instance sends one): not a message type, and
        // lcm-logger records it, so a played-back log carries it too.
        if (name.equals("LCM_SELF_TEST")) return;
        synchronized (channels) {
          if (done) return;
          Channel c = channels.get(name);
          try {
            final long fingerprint = ins.available() >= 8 ? ins.readLong() : 0;
            ins.reset();
            if (c == null) {
              c = new Channel();
              c.fingerprint = fingerprint;
              c.cls = types.getClassByFingerprint(fingerprint);
              channels.put(name, c);
            } else if (c.fingerprint != fingerprint) {
              c.fingerprintChanged = true;   // lcm-spy would show it as undecodable
            }
            ++c.received;
            if (c.cls == null || c.fingerprint != fingerprint) return;
            final Constructor<?> ctor = c.cls.getConstructor(DataInput.class);
            ctor.newInstance(ins);
          } catch (Exception e) {
            ++c.undecodable;
            if (c.firstError == null) {
              final Throwable cause = e.getCause() != null ? e.getCause() : e;
              c.firstError = cause.toString();
            }
          }
        }
      }
    });
    System.out.println(String.format("lcdr-spy --check: listening %.1f s on %s", seconds, url));
    System.out.flush();
    Thread.sleep((long) (seconds * 1000.0));
    // The table is printed under the lock and the JVM exits with it; lcm.close() here would
    // only add its reader thread's "Socket closed" to the output.

    int bad = 0;
    long total = 0;
    synchronized (channels) {
      done = true;
      System.out.println(String.format("%-20s %-32s %10s %12s", "CHANNEL", "TYPE", "MESSAGES", "UNDECODABLE"));
      for (Map.Entry<String, Channel> e : channels.entrySet()) {
        final Channel c = e.getValue();
        final String type = c.cls == null ? String.format("?? %016x", c.fingerprint) : c.cls.getName();
        System.out.println(String.format("%-20s %-32s %10d %12d", e.getKey(), type, c.received, c.undecodable));
        if (c.cls == null) {
          System.out.println("  " + e.getKey() + ": no type on the class path has fingerprint "
              + String.format("%016x", c.fingerprint));
          ++bad;
        } else if (c.fingerprintChanged) {
          System.out.println("  " + e.getKey() + ": messages with more than one fingerprint");
          ++bad;
        } else if (c.undecodable > 0) {
          System.out.println("  " + e.getKey() + ": " + c.undecodable + " undecodable, first: " + c.firstError);
          ++bad;
        }
        total += c.received;
      }
      if (total == 0) {
        System.out.println("lcdr-spy --check: no message received on " + url);
        System.exit(1);
      }
      if (bad > 0) {
        System.out.println("lcdr-spy --check: " + bad + " of " + channels.size() + " channels not decoded");
        System.exit(1);
      }
      System.out.println("lcdr-spy --check: " + channels.size() + " channels, " + total
          + " messages, all decoded");
    }
    System.exit(0);
  }
}
