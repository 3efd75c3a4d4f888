; expect: 6:5 unsupported: timed initial literals
(define (problem b1)
  (:domain blocks)
  (:objects a b)
  (:init (clear a)
   (at 10 (clear b)))
  (:goal (on a b)))
